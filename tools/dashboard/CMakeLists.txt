# railsan-dashboard: the live view of a run over HTTP (cpp-httplib), from the run's DDS topics.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# Its options, declared once (a launcher writes them with to_argv).
add_library(railsan_dashboard_options STATIC dashboard_options.cpp)
target_include_directories(railsan_dashboard_options PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_dashboard_options PRIVATE railsan_app CLI11::CLI11 fmt::fmt railsan_warnings)

# What it knows of the run and how it shows it, without DDS.
add_library(railsan_dashboard_state STATIC live_state.cpp metrics.cpp)
target_include_directories(railsan_dashboard_state PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_dashboard_state PUBLIC railsan_protocol nlohmann_json::nlohmann_json
                      PRIVATE railsan_render OpenCV::imgproc OpenCV::imgcodecs fmt::fmt railsan_warnings)

add_executable(railsan-dashboard main.cpp http_service.cpp page.cpp)
target_compile_definitions(railsan-dashboard PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan-dashboard PRIVATE railsan_dashboard_options railsan_dashboard_state railsan_wire railsan_dds
                      railsan_app PkgConfig::HTTPLIB CLI11::CLI11 spdlog::spdlog fmt::fmt railsan_warnings)
