add_subdirectory(railsan)
