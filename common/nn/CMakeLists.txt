find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(railsan_nn gemm.cpp layers.cpp network.cpp)
target_include_directories(railsan_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_nn PUBLIC Eigen3::Eigen railsan_base PRIVATE fmt::fmt railsan_warnings)
target_compile_options(railsan_nn PRIVATE -fno-math-errno)
# GCC 12 reports false maybe-uninitialized warnings inside its own AVX-512 intrinsics (clang has no
# such option: the fuzz build, tests/fuzz).
set_source_files_properties(gemm.cpp layers.cpp PROPERTIES COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
