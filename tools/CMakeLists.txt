add_subdirectory(railsan)
add_subdirectory(wifi)
