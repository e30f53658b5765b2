# Parsing, anonymisation, mapping and clustering of WiFi positions (issue 6); railsan-wifi builds on it.
find_package(OpenSSL REQUIRED)  # HMAC-SHA256 for the anonymous ids
add_library(railsan_wifi anonymize.cpp station_frame.cpp recording.cpp clusters.cpp updates.cpp)
target_include_directories(railsan_wifi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_wifi PUBLIC railsan_sim
                      PRIVATE OpenSSL::Crypto nlohmann_json::nlohmann_json yaml-cpp fmt::fmt railsan_warnings)
