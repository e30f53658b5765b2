# The libFuzzer targets (docs/fuzzing.md): one executable per parser of untrusted input, each
# calling the function the programs call on those bytes. Built only with -DRAILSAN_FUZZ=ON and
# clang (tests/fuzz/run.sh); the libraries they link are instrumented by instrument.cmake.
# `cmake --build build-fuzz --target railsan_fuzzers` builds them and only the libraries they need.
add_custom_target(railsan_fuzzers)

set(RAILSAN_FUZZ_TARGETS "" CACHE INTERNAL "")
function(railsan_fuzzer name)
  add_executable(fuzz_${name} targets/${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} fmt::fmt railsan_warnings)
  add_dependencies(railsan_fuzzers fuzz_${name})
  set(RAILSAN_FUZZ_TARGETS ${RAILSAN_FUZZ_TARGETS} ${name} CACHE INTERNAL "")
endfunction()

# Files: station maps (YAML + PGM/PNG), simulation configs, --set, checkpoints, WiFi recordings,
# the WiFi station file and its timetable, a team folder's team.json.
railsan_fuzzer(map_yaml railsan_mapio)
railsan_fuzzer(map_image railsan_mapio)
railsan_fuzzer(sim_config railsan_config)
railsan_fuzzer(config_override railsan_config)
railsan_fuzzer(checkpoint_file railsan_checkpoint railsan_server_state railsan_mapio)
railsan_fuzzer(checkpoint_payload railsan_checkpoint railsan_server_state railsan_checkpoint_framing railsan_mapio)
railsan_fuzzer(wifi_recording railsan_wifi railsan_mapio)
railsan_fuzzer(station_file railsan_crowd_sim railsan_wifi railsan_mapio)
railsan_fuzzer(timetable railsan_crowd_sim)
railsan_fuzzer(team_file railsan_team_file)

# The network: the CDR bytes of one DDS sample of each type the server reads, deserialized by the
# generated PubSubType and handled as the server handles it; and the types an agent reads.
railsan_fuzzer(wire_agent_hello railsan_wire railsan_lockstep railsan_mapio)
railsan_fuzzer(wire_agent_action railsan_wire railsan_lockstep railsan_mapio)
railsan_fuzzer(wire_agent_telemetry railsan_wire railsan_lockstep railsan_mapio)
railsan_fuzzer(wire_cluster_observation railsan_wire railsan_mapio)
railsan_fuzzer(wire_agent_side railsan_wire)

# Writes the hand-made seeds of the binary formats (checkpoints, DDS samples) with the project's
# own writers: tests/fuzz/run.sh --seeds. Not a fuzz target, so not part of railsan_fuzzers.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(fuzz_make_seeds PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(fuzz_make_seeds PRIVATE railsan_checkpoint railsan_server_state railsan_idl railsan_protocol
                      railsan_mapio fmt::fmt railsan_warnings)
