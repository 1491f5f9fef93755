cmake_minimum_required(VERSION 3.25)
project(hydtune VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# ccache (scripts/install-deps.sh installs it) makes a rebuild of unchanged units, in this tree
# or a second clone (CCACHE_BASEDIR, scripts/test.sh), a cache lookup.
option(HYDTUNE_CCACHE "Compile through ccache when it is installed" ON)
find_program(HYDTUNE_CCACHE_PROGRAM ccache)
if(HYDTUNE_CCACHE AND HYDTUNE_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${HYDTUNE_CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${HYDTUNE_CCACHE_PROGRAM})
endif()

option(HYDTUNE_BUILD_TESTS "Build tests and benchmarks" ON)
# The sanitizer build leaves the benchmarks out: timings under ASan mean nothing.
option(HYDTUNE_BENCHMARKS "Build the Google Benchmark executables (tests/bench)" ON)
# libFuzzer targets (tests/fuzz, needs clang and HYDTUNE_BUILD_TESTS): use the "fuzz" preset.
option(HYDTUNE_FUZZ "Build the libFuzzer targets" OFF)

# Everything comes from Debian 12's packages; nothing is vendored or downloaded.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt 2.7 REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED)
# Debian's static dense solver names the shared dense matrix as its dependency; the static one
# holds the same code and lets `hydtune` link with no shared library at all (src/CMakeLists.txt).
set_target_properties(SUNDIALS::sunlinsoldense_static PROPERTIES INTERFACE_LINK_LIBRARIES
                      "$<LINK_ONLY:-lm>;SUNDIALS::sunmatrixdense_static")
find_package(CLI11 2.1 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
if(HYDTUNE_BUILD_TESTS)
  find_package(GTest REQUIRED)
  if(HYDTUNE_BENCHMARKS)
    find_package(benchmark REQUIRED)
  endif()
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# The math functions need not set errno (nothing reads it after them): sqrt becomes one
# instruction without a branch to the library for a negative argument. Same results, bit for
# bit; the Monte Carlo check benchmark ran 6-7 % faster (docs/benchmarks.md).
add_compile_options(-fno-math-errno)

# models -> core -> (identify, tune) -> hydtune
add_subdirectory(models)
add_subdirectory(src)
add_subdirectory(identify)
add_subdirectory(tune)
add_subdirectory(src/deploy)
# the Python package (src/python/CMakeLists.txt); the sanitizer tree leaves it out (a module
# loaded into an uninstrumented python3 cannot carry ASan's runtime).
option(HYDTUNE_PYTHON "Build the Python package (needs python3-dev and pybind11-dev)" ON)
if(HYDTUNE_PYTHON)
  add_subdirectory(src/python)
endif()
# examples on the C ABI and the Python package (examples/CMakeLists.txt)
add_subdirectory(examples)
# install rules, the CMake and pkg-config packages, CPack (src/deploy/cmake/hydtune_install.cmake)
include(src/deploy/cmake/hydtune_install.cmake)

if(HYDTUNE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # The deploy runtime's C ABI, install and packages (tests/deploy/CMakeLists.txt).
  add_subdirectory(tests/deploy)
endif()
