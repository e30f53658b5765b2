# What every library may use and that depends on nothing of railsan: the deterministic RNG
# (rng.h) and the spread of a set of figures with its confidence interval (stats.h).
add_library(railsan_base INTERFACE)
target_include_directories(railsan_base INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
