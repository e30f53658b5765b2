add_subdirectory(railsan)
add_subdirectory(wifi)
add_subdirectory(dashboard)
