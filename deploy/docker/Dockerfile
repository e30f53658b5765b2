# railsan in containers: a build stage that compiles the four binaries, then a runtime stage with
# only their shared libraries, the station data and the Fast DDS profiles.
#
#   deploy/docker/base-image.sh                       # once, without a registry: makes the base
#   docker build -f deploy/docker/Dockerfile -t railsan:latest .
#
# BASE is a Debian 12 image. Here it is made locally (base-image.sh); with a registry,
# --build-arg BASE=debian:bookworm-slim does the same.
ARG BASE=railsan/debian:bookworm

FROM ${BASE} AS build
ENV DEBIAN_FRONTEND=noninteractive
# PREBUILT: a folder of the context holding the four binaries already built on a Debian 12 host
# with the same packages and flags (tests/faults/run.sh passes build/bin after the test suite has
# built and tested them). Then the build stage copies them instead of installing the toolchain and
# compiling them again; the runtime stage is the same either way.
ARG PREBUILT=
COPY deploy/setup.sh /src/deploy/setup.sh
RUN if [ -z "$PREBUILT" ]; then bash /src/deploy/setup.sh && rm -rf /var/lib/apt/lists/*; fi
COPY . /src
# RAILSAN_CPU: the instruction set (CMakeLists.txt); x86-64 runs on any x86-64 host.
ARG RAILSAN_CPU=x86-64-v3
RUN mkdir -p /opt/railsan/bin /opt/railsan/share/deploy \
 && if [ -n "$PREBUILT" ]; then \
      for b in railsan railsan-server railsan-agent railsan-wifi railsan-dashboard; do \
        [ -x "/src/$PREBUILT/$b" ] || { echo "PREBUILT=$PREBUILT has no executable $b" >&2; exit 1; }; \
        cp "/src/$PREBUILT/$b" /opt/railsan/bin/; done; \
    else \
      cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DRAILSAN_CPU=${RAILSAN_CPU} \
        -DRAILSAN_BUILD_TESTS=OFF -DRAILSAN_BUILD_BENCHMARKS=OFF >/dev/null \
      && cmake --build /build --target railsan railsan-server railsan-agent railsan-wifi railsan-dashboard \
      && cp /build/bin/railsan /build/bin/railsan-server /build/bin/railsan-agent /build/bin/railsan-wifi \
            /build/bin/railsan-dashboard /opt/railsan/bin/; \
    fi \
 && cp -r /src/maps /src/teams /opt/railsan/share/ \
 && cp -r /src/deploy/fastdds /opt/railsan/share/deploy/ \
 && mkdir -p /opt/railsan/share/railsan && cp /src/tools/plot/railsan_plot.py /opt/railsan/share/railsan/

FROM ${BASE} AS runtime
ENV DEBIAN_FRONTEND=noninteractive
# The shared libraries of the five binaries (and the Discovery Server, fastdds-tools); nothing to
# build with. No python3-matplotlib (about 150 MB with numpy): railsan in the image draws its
# figures with OpenCV; adding the package to this list makes share/railsan/railsan_plot.py draw them.
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 \
      libprotobuf32 libyaml-cpp0.7 libspdlog1.10 libfmt9 libssl3 libcpp-httplib0.11 fastdds-tools >/dev/null \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb
COPY --from=build /opt/railsan /opt/railsan
COPY deploy/docker/entrypoint.sh /opt/railsan/bin/railsan-entrypoint
ENV PATH=/opt/railsan/bin:$PATH \
    RAILSAN_DATA_DIR=/opt/railsan/share \
    RAILSAN_FASTDDS_PROFILE=udp
# Run outputs (the server's run folder and state) and the team's checkpoints.
VOLUME ["/runs", "/teams"]
WORKDIR /runs
ENTRYPOINT ["railsan-entrypoint"]
CMD ["help"]
