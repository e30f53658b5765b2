cmake_minimum_required(VERSION 3.22)
project(railsan VERSION 0.1.0 LANGUAGES CXX)

# Release unless the user asks otherwise: training and the step benchmark are the hot paths.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

# The instruction set: x86-64-v3 (AVX2 + FMA, every x86-64 server CPU since about 2015) makes the
# network's matrix products 1.7-1.9x faster than the x86-64 baseline (docs/learning.md);
# x86-64-v4 (AVX-512) measured 0-10% faster, depending on the host. Binaries check at start that
# the CPU has what they were built for. -DRAILSAN_CPU=x86-64 builds for any x86-64; native, for this machine only.
set(RAILSAN_CPU "x86-64-v3" CACHE STRING "target instruction set: x86-64, x86-64-v3, x86-64-v4 or native")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_compile_options(-march=${RAILSAN_CPU})
  if(RAILSAN_CPU STREQUAL "x86-64-v4" OR RAILSAN_CPU STREQUAL "native")
    # GCC 12 reports false maybe-uninitialized warnings inside its own AVX-512 intrinsics.
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code everywhere, so that the Python module (python/, a shared object) links
# the same static libraries as the binaries. -fno-semantic-interposition keeps GCC's inlining as
# it is without -fPIC (Debian's binaries are -fPIE already), so the code and its floats do not change.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-fno-semantic-interposition)
endif()
# The gold linker (binutils': there wherever GCC is): it links the project's executables in about
# half of the default linker's time (a sanitized test program: 2.1 s -> 1.0 s), and a cold build
# links about 60 of them three times over (Release, sanitizers, fuzzers). Empty: the compiler's default.
set(RAILSAN_LINKER "gold" CACHE STRING "the linker, as -fuse-ld= takes it (gold, bfd, mold, lld); empty: the default")
if(RAILSAN_LINKER)
  include(CheckLinkerFlag)
  string(MAKE_C_IDENTIFIER "RAILSAN_LINKER_${RAILSAN_LINKER}_WORKS" linker_check)
  check_linker_flag(CXX "-fuse-ld=${RAILSAN_LINKER}" ${linker_check})
  if(${linker_check})
    add_link_options(-fuse-ld=${RAILSAN_LINKER})
  else()
    message(STATUS "railsan: the linker '${RAILSAN_LINKER}' does not work here; linking with the default one")
  endif()
endif()

# Sanitizers for every project target (tests/sanitize.sh sets -DRAILSAN_SANITIZE=address,undefined):
# the list goes to -fsanitize= for compiling and linking; any undefined-behaviour report aborts.
# GCC's instrumentation defeats its own flow analysis: it reports maybe-uninitialized inside
# libstdc++ (std::regex's std::function states), so that warning is off in these builds only.
set(RAILSAN_SANITIZE "" CACHE STRING "sanitizers for every target, as -fsanitize= takes them (e.g. address,undefined); empty: none")
if(RAILSAN_SANITIZE)
  add_compile_options(-fsanitize=${RAILSAN_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=${RAILSAN_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # With GCC's shared runtimes (libasan.so and libubsan.so side by side) UBSan's reports go to stderr
  # whatever its log_path says (GCC 12); linked statically, both write where their log_path says.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_link_options(-static-libasan -static-libubsan)
  endif()
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(RAILSAN_BUILD_TESTS "Build the test suite" ON)
option(RAILSAN_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

find_package(RailsanOpenCV REQUIRED)      # core, imgproc, imgcodecs only
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Warnings as errors for project code only (not for generated or third-party code).
add_library(railsan_warnings INTERFACE)
target_compile_options(railsan_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion -Werror)

# Where the shipped data lives, so binaries and tests find the default station without flags.
set(RAILSAN_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# libFuzzer targets (tests/fuzz/run.sh, docs/fuzzing.md): clang only, in a build folder of their own.
option(RAILSAN_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; instruments every library)" OFF)
if(RAILSAN_FUZZ)
  include(tests/fuzz/instrument.cmake)
endif()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(server)
add_subdirectory(agent)
add_subdirectory(tools)
add_subdirectory(python)

if(RAILSAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RAILSAN_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(RAILSAN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
