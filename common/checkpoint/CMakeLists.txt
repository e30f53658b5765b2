# The generated Protobuf code is its own library, built without the project's -Werror.
find_package(Protobuf REQUIRED)
add_library(railsan_checkpoint_pb STATIC checkpoint.proto)
protobuf_generate(TARGET railsan_checkpoint_pb LANGUAGE cpp PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(railsan_checkpoint_pb SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(railsan_checkpoint_pb PUBLIC protobuf::libprotobuf)
set_target_properties(railsan_checkpoint_pb PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(railsan_checkpoint checkpoint.cpp)
target_include_directories(railsan_checkpoint PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_checkpoint PUBLIC railsan_dqn PRIVATE railsan_checkpoint_pb railsan_protocol fmt::fmt railsan_warnings)
target_compile_definitions(railsan_checkpoint PRIVATE RAILSAN_VERSION="${PROJECT_VERSION}")
