add_library(railsan_runlog csv_table.cpp rows.cpp run_folder.cpp)
target_include_directories(railsan_runlog PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_runlog PUBLIC nlohmann_json::nlohmann_json PRIVATE fmt::fmt railsan_warnings)
