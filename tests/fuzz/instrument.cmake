# RAILSAN_FUZZ: included by the top-level CMakeLists.txt before any library is defined, so that
# every library the fuzz targets link is built with AddressSanitizer, UndefinedBehaviorSanitizer and
# libFuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link). The targets themselves add
# -fsanitize=fuzzer (libFuzzer's main) in tests/fuzz/CMakeLists.txt. docs/fuzzing.md.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RAILSAN_FUZZ needs clang and libFuzzer (Debian: clang-14 libclang-rt-14-dev); "
                      "configure with CXX=clang++-14, as tests/fuzz/run.sh does")
endif()
# Any undefined behaviour stops the run (libFuzzer then saves the input as a crash).
add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
add_link_options(-fsanitize=address,undefined)
