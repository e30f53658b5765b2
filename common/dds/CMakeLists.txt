# The participant, topics and QoS helpers every railsan process uses, over the generated types
# (idl/CMakeLists.txt) and the wire mapping (common/protocol's railsan_wire).
find_package(fastrtps REQUIRED)

# OpenSSL (libssl-dev, Fast DDS's own crypto library): security.cpp checks certificates and
# signatures itself before Fast DDS does, so that a broken or tampered file is named in the error.
find_package(OpenSSL REQUIRED)
add_library(railsan_dds node.cpp agent_guard.cpp security.cpp shm_cleanup.cpp domain_probe.cpp)
target_include_directories(railsan_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_dds PUBLIC railsan_idl railsan_wire spdlog::spdlog PRIVATE fmt::fmt OpenSSL::Crypto railsan_warnings)
