# A rig program's CMake project against an installed hydtune: find_package(hydtune), then
# the C ABI (hydtune::runtime) from C and the archive (hydtune::runtime_static) from C++, and
# the C++ runtime (hydtune::deploy: hydtune::deploy::Runtime) from C++.
cmake_minimum_required(VERSION 3.25)
project(rig LANGUAGES C CXX)
find_package(hydtune 0.1 REQUIRED)
add_executable(rig_c ${SMOKE_SOURCE})
set_target_properties(rig_c PROPERTIES C_STANDARD 99)
target_link_libraries(rig_c PRIVATE hydtune::runtime m)
add_executable(rig_static ${SMOKE_SOURCE})
target_link_libraries(rig_static PRIVATE hydtune::runtime_static m)
add_executable(rig_cxx rig_cxx.cpp)
target_link_libraries(rig_cxx PRIVATE hydtune::deploy)
