# The Python package `hydtune` (pybind11, for Debian's /usr/bin/python3): the deploy runtime,
# simulate, analyze, check, optimize and identify, from position-independent copies of the
# libraries (the runtime's objects, and the simulator's, tuner's and identification's sources
# compiled here against SUNDIALS', NLopt's and Ceres' shared libraries).
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the package is built for")
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG PATHS /usr/lib/cmake/pybind11)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "hydtune: no Python package (needs python3-dev and pybind11-dev)")
  return()
endif()
get_target_property(HYDTUNE_PY_SIM_SOURCES hydtune_sim SOURCES)
get_target_property(HYDTUNE_PY_IO_SIM_SOURCES hydtune_io_sim SOURCES)
# analyze and check (hydtune_tune), optimize (its NLopt search), identify (Ceres).
get_target_property(HYDTUNE_PY_TUNE_SOURCES hydtune_tune SOURCES)
get_target_property(HYDTUNE_PY_SEARCH_SOURCES hydtune_tune_search SOURCES)
get_target_property(HYDTUNE_PY_IDENTIFY_SOURCES hydtune_identify SOURCES)
pybind11_add_module(hydtune_python MODULE NO_EXTRAS module.cpp ${HYDTUNE_PY_SIM_SOURCES}
                    ${HYDTUNE_PY_IO_SIM_SOURCES} ${HYDTUNE_PY_TUNE_SOURCES}
                    ${HYDTUNE_PY_SEARCH_SOURCES} ${HYDTUNE_PY_IDENTIFY_SOURCES}
                    $<TARGET_OBJECTS:hydtune_runtime_objects>)
set_target_properties(hydtune_python PROPERTIES OUTPUT_NAME _hydtune
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/hydtune
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(hydtune_python PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_compile_definitions(hydtune_python PRIVATE HYDTUNE_VERSION="${PROJECT_VERSION}")
find_package(Threads REQUIRED)
target_link_libraries(hydtune_python PRIVATE hydtune_models Eigen3::Eigen
                      nlohmann_json::nlohmann_json SUNDIALS::cvode SUNDIALS::arkode
                      SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
                      NLopt::nlopt Ceres::ceres Threads::Threads)
# The package as it installs, in the build tree too (PYTHONPATH=build/src/python).
configure_file(hydtune/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/hydtune/__init__.py COPYONLY)
set(HYDTUNE_PYTHON_DIR lib/python3/dist-packages CACHE STRING
    "Where cmake --install puts the Python package, under the prefix")
install(TARGETS hydtune_python LIBRARY DESTINATION ${HYDTUNE_PYTHON_DIR}/hydtune
        COMPONENT python)
install(FILES hydtune/__init__.py DESTINATION ${HYDTUNE_PYTHON_DIR}/hydtune COMPONENT python)
set(HYDTUNE_PYTHON_BUILD_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
