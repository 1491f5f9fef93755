# Deploy runtime: loads CONTROLLER.json once; Step allocates nothing and throws nothing. It links
# the controllers (hydtune_core) and the controller-file reader (hydtune_io) only: no SUNDIALS,
# Ceres or NLopt (docs/architecture.md: the link line of a rig program).
add_library(hydtune_deploy STATIC runtime.cpp)
target_link_libraries(hydtune_deploy PUBLIC hydtune_io)
# A closed-loop demonstration on a simulated rig (docs/deployment.md); the rig is the
# plant's fixed-step RK4, so the demo links no solver either.
add_executable(hydtune_deploy_demo demo_main.cpp)
target_link_libraries(hydtune_deploy_demo PRIVATE hydtune_deploy CLI11::CLI11)

# The runtime behind the C ABI (hydtune_runtime.h): libhydtune_runtime.so and .a, from position-
# independent copies of the runtime, the controllers (hydtune_core) and the controller-file
# reader (hydtune_io), compiled with C++ symbols hidden; the shared library exports hydtune_*
# only (hydtune_runtime.map). No SUNDIALS, Ceres or NLopt: hydtune_core and hydtune_io link none.
get_target_property(HYDTUNE_RUNTIME_CORE_SOURCES hydtune_core SOURCES)
get_target_property(HYDTUNE_RUNTIME_IO_SOURCES hydtune_io SOURCES)
add_library(hydtune_runtime_objects OBJECT runtime.cpp c_api.cpp ${HYDTUNE_RUNTIME_CORE_SOURCES}
                                           ${HYDTUNE_RUNTIME_IO_SOURCES})
set_target_properties(hydtune_runtime_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_definitions(hydtune_runtime_objects PRIVATE HYDTUNE_RUNTIME_BUILD
                           HYDTUNE_VERSION="${PROJECT_VERSION}")
target_include_directories(hydtune_runtime_objects PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(hydtune_runtime_objects PRIVATE hydtune_models Eigen3::Eigen
                      nlohmann_json::nlohmann_json)
set(HYDTUNE_RUNTIME_PUBLIC_HEADER ${CMAKE_CURRENT_SOURCE_DIR}/hydtune_runtime.h)
# The header as installed (<hydtune/hydtune_runtime.h>), for targets in this tree too.
set(HYDTUNE_RUNTIME_INCLUDE ${CMAKE_CURRENT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${HYDTUNE_RUNTIME_INCLUDE}/hydtune)
configure_file(hydtune_runtime.h ${HYDTUNE_RUNTIME_INCLUDE}/hydtune/hydtune_runtime.h COPYONLY)

add_library(hydtune_runtime_shared SHARED $<TARGET_OBJECTS:hydtune_runtime_objects>)
set_target_properties(hydtune_runtime_shared PROPERTIES OUTPUT_NAME hydtune_runtime
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                      LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hydtune_runtime.map)
target_link_options(hydtune_runtime_shared PRIVATE
                    -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/hydtune_runtime.map
                    -Wl,--as-needed)
# Every symbol resolved at link time; not under the sanitizers, whose runtime (clang's) the
# executable brings.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  target_link_options(hydtune_runtime_shared PRIVATE -Wl,--no-undefined)
endif()
target_include_directories(hydtune_runtime_shared PUBLIC
                           $<BUILD_INTERFACE:${HYDTUNE_RUNTIME_INCLUDE}>
                           $<INSTALL_INTERFACE:include>)
add_library(hydtune_runtime_static STATIC $<TARGET_OBJECTS:hydtune_runtime_objects>)
set_target_properties(hydtune_runtime_static PROPERTIES OUTPUT_NAME hydtune_runtime)
target_include_directories(hydtune_runtime_static PUBLIC
                           $<BUILD_INTERFACE:${HYDTUNE_RUNTIME_INCLUDE}>
                           $<INSTALL_INTERFACE:include>)
# The archive as one relocatable object whose hidden symbols are made local (ld -r, then
# objcopy --localize-hidden): a program linking it, with a copy of hydtune's C++ libraries of
# its own or not, sees the hydtune_* functions only (and a few template statics the toolchain
# keeps unique, which cannot clash).
add_custom_command(TARGET hydtune_runtime_static POST_BUILD
  COMMAND ${CMAKE_LINKER} -r --whole-archive $<TARGET_FILE:hydtune_runtime_static>
          -o hydtune_runtime_all.o
  COMMAND ${CMAKE_OBJCOPY} --localize-hidden hydtune_runtime_all.o
  COMMAND ${CMAKE_COMMAND} -E rm -f $<TARGET_FILE:hydtune_runtime_static>
  COMMAND ${CMAKE_AR} rcs $<TARGET_FILE:hydtune_runtime_static> hydtune_runtime_all.o
  COMMAND ${CMAKE_COMMAND} -E rm -f hydtune_runtime_all.o
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} VERBATIM)
# A C program linking the archive needs the C++ library and libm.
target_link_libraries(hydtune_runtime_static INTERFACE stdc++ m)
add_library(hydtune::runtime ALIAS hydtune_runtime_shared)
add_library(hydtune::runtime_static ALIAS hydtune_runtime_static)

# The C++ runtime for installed C++ programs (hydtune::deploy, docs/deploy-c-python.md): the
# runtime's objects as one archive (their hidden visibility matters to a shared library only),
# with deploy/runtime.h and the headers it includes, installed under include/hydtune/cxx.
add_library(hydtune_deploy_cxx STATIC $<TARGET_OBJECTS:hydtune_runtime_objects>)
set_target_properties(hydtune_deploy_cxx PROPERTIES EXPORT_NAME deploy)
target_include_directories(hydtune_deploy_cxx INTERFACE
                           $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                           $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/models>
                           $<BUILD_INTERFACE:${HYDTUNE_RUNTIME_INCLUDE}>
                           $<INSTALL_INTERFACE:include/hydtune/cxx>
                           $<INSTALL_INTERFACE:include>)
target_compile_features(hydtune_deploy_cxx INTERFACE cxx_std_20)
add_library(hydtune::deploy ALIAS hydtune_deploy_cxx)
