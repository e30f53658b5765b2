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

# The ROS 2 messages railsan publishes with --ros2 (idl/ros2/, docs/ros2.md): written from the ROS 2
# message definitions, in the DDS names rmw_fastrtps uses (<pkg>::msg::dds_::<Type>_), generated
# the same way into railsan_ros2_idl. Only the bridge (common/ros2) and its tests link it.
set(ros2_names builtin_interfaces std_msgs geometry_msgs nav_msgs rmw_dds_common)
set(ros2_idl_dir ${CMAKE_CURRENT_SOURCE_DIR}/ros2)
set(ros2_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated_ros2)
set(ros2_idls)
set(ros2_outputs)
set(ros2_sources)
foreach(n IN LISTS ros2_names)
  list(APPEND ros2_idls ${ros2_idl_dir}/${n}.idl)
  list(APPEND ros2_sources ${ros2_gen_dir}/${n}.cxx ${ros2_gen_dir}/${n}PubSubTypes.cxx)
  list(APPEND ros2_outputs ${ros2_gen_dir}/${n}.h ${ros2_gen_dir}/${n}PubSubTypes.h)
endforeach()
add_custom_command(
  OUTPUT ${ros2_sources} ${ros2_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ros2_gen_dir}
  COMMAND ${FASTDDSGEN} -replace -d ${ros2_gen_dir} -I ${ros2_idl_dir} ${ros2_idls} > ${ros2_gen_dir}/fastddsgen.log
  DEPENDS ${ros2_idls}
  COMMENT "fastddsgen idl/ros2/*.idl"
  VERBATIM)

add_library(railsan_ros2_idl STATIC ${ros2_sources})
target_include_directories(railsan_ros2_idl SYSTEM PUBLIC ${ros2_gen_dir})
target_link_libraries(railsan_ros2_idl PUBLIC fastrtps fastcdr)
set_target_properties(railsan_ros2_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
