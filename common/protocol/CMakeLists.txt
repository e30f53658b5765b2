# railsan_protocol: the DDS-free side of the wire (encodings, the messages as plain structs, every
# check of what comes off the wire); the cores and the in-process runner link only this.
add_library(railsan_protocol codec.cpp messages.cpp server_status.cpp)
target_include_directories(railsan_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_protocol PUBLIC railsan_sim PRIVATE railsan_wifi fmt::fmt railsan_warnings)

# railsan_wire: the messages to and from the generated types (idl/), for the DDS adapters.
add_library(railsan_wire wire.cpp)
target_link_libraries(railsan_wire PUBLIC railsan_protocol railsan_idl PRIVATE fmt::fmt railsan_warnings)
