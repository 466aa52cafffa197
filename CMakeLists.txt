# vsearch: active visual search with the visibility map, as services over Fast DDS.
# One build tree at build/; libraries in common/, one executable per service in services/,
# the launcher and tools in tools/, multi-process tests in tests/, benchmarks in tests/bench/.
cmake_minimum_required(VERSION 3.22)
project(vsearch VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(VSEARCH_BUILD_TESTS "Build the tests" ON)
option(VSEARCH_BUILD_BENCH "Build build/bench/vsearch_bench" ON)
option(VSEARCH_SANITIZE "Build with ASan+UBSan" OFF)
option(VSEARCH_FUZZ "Build the fuzz targets as libFuzzer binaries (clang; tools/fuzz/run.sh)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(VsearchTargets)
include(VsearchIdl)

if(VSEARCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common filters kdtree sample_consensus)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(OpenSSL REQUIRED)  # sha256 and base64 of the files a recording carries

# Where the launcher and the tests find deploy/ (QoS profiles, scenes) and the shared data.
set(VSEARCH_DEPLOY_DIR ${CMAKE_SOURCE_DIR}/deploy)
set(VSEARCH_DATA_DIR ${CMAKE_SOURCE_DIR}/../shared/data CACHE PATH
    "the reference data (real OctoMap, object photos) that tests and benchmarks read; never copied here")

if(VSEARCH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(tools)
if(VSEARCH_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(VSEARCH_BUILD_BENCH)
  add_subdirectory(tests/bench)
endif()
if(VSEARCH_BUILD_TESTS OR VSEARCH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
