# The DDS contract (railsan.idl) compiled by fastddsgen at build time into railsan_idl: the
# generated types and their PubSubTypes. Generated code is built, never committed, and not held to
# the project's warning flags. It sits below both the wire mapping (common/protocol's railsan_wire)
# and the transport (common/dds), so that neither has to reach into the other for the types.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(idl ${CMAKE_CURRENT_SOURCE_DIR}/railsan.idl)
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
