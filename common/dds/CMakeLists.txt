# The DDS contract (idl/railsan.idl) compiled by fastddsgen at build time, plus the participant and
# QoS helpers every railsan process uses. Generated code is built, never committed, and not held to
# the project's warning flags.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(idl ${PROJECT_SOURCE_DIR}/idl/railsan.idl)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(gen_sources ${gen_dir}/railsan.cxx ${gen_dir}/railsanPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${gen_sources} ${gen_dir}/railsan.h ${gen_dir}/railsanPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${FASTDDSGEN} -replace -d ${gen_dir} ${idl} > ${gen_dir}/fastddsgen.log
  DEPENDS ${idl}
  COMMENT "fastddsgen idl/railsan.idl"
  VERBATIM)

add_library(railsan_idl STATIC ${gen_sources})
target_include_directories(railsan_idl SYSTEM PUBLIC ${gen_dir})
target_link_libraries(railsan_idl PUBLIC fastrtps fastcdr)
set_target_properties(railsan_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

# OpenSSL (libssl-dev, Fast DDS's own crypto library): security.cpp checks certificates and
# signatures itself before Fast DDS does, so that a broken or tampered file is named in the error.
find_package(OpenSSL REQUIRED)
add_library(railsan_dds node.cpp agent_guard.cpp security.cpp shm_cleanup.cpp domain_probe.cpp)
target_include_directories(railsan_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_dds PUBLIC railsan_idl railsan_protocol spdlog::spdlog PRIVATE fmt::fmt OpenSSL::Crypto railsan_warnings)
