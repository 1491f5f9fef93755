file(GLOB HYDTUNE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_library(hydtune_core STATIC ${HYDTUNE_CORE_SOURCES})
target_include_directories(hydtune_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hydtune_core
  PUBLIC hydtune_models nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
target_compile_definitions(hydtune_core PUBLIC HYDTUNE_VERSION="${PROJECT_VERSION}")

file(GLOB HYDTUNE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(hydtune ${HYDTUNE_CLI_SOURCES})
target_link_libraries(hydtune PRIVATE hydtune_core CLI11::CLI11)
