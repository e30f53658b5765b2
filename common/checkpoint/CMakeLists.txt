# The generated Protobuf code is its own library, built without the project's -Werror.
find_package(Protobuf REQUIRED)
add_library(railsan_checkpoint_pb STATIC checkpoint.proto server_state.proto)
protobuf_generate(TARGET railsan_checkpoint_pb LANGUAGE cpp PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(railsan_checkpoint_pb SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(railsan_checkpoint_pb PUBLIC protobuf::libprotobuf)
set_target_properties(railsan_checkpoint_pb PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The frame (header, payload, checksum, atomic write) that every railsan state file shares.
add_library(railsan_checkpoint_framing framing.cpp)
target_include_directories(railsan_checkpoint_framing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_checkpoint_framing PRIVATE protobuf::libprotobuf railsan_protocol fmt::fmt railsan_warnings)

add_library(railsan_checkpoint checkpoint.cpp)
target_include_directories(railsan_checkpoint PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_checkpoint PUBLIC railsan_dqn PRIVATE railsan_checkpoint_pb railsan_checkpoint_framing railsan_protocol
                      fmt::fmt railsan_warnings)
target_compile_definitions(railsan_checkpoint PRIVATE RAILSAN_VERSION="${PROJECT_VERSION}")

# The server's state (railsan-server --resume): apart from the learner's checkpoints, so that the
# server does not link the DQN.
add_library(railsan_server_state server_state.cpp)
target_include_directories(railsan_server_state PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_server_state PUBLIC railsan_sim PRIVATE railsan_checkpoint_pb railsan_checkpoint_framing fmt::fmt
                      railsan_warnings)
