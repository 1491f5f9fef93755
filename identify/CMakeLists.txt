# Identification: equation-error start, Ceres multiple-shooting refinement, covariance, replay
# validation. models -> core -> identify -> CLI; must not depend on tune/.
file(GLOB HYDTUNE_IDENTIFY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hydtune_identify STATIC ${HYDTUNE_IDENTIFY_SOURCES})
target_include_directories(hydtune_identify PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hydtune_identify PUBLIC hydtune_io_sim Ceres::ceres)
add_executable(hydtune-identify ${HYDTUNE_IDENTIFY_CLI_SOURCES})
target_link_libraries(hydtune-identify PRIVATE hydtune_identify hydtune_cli_common)
# Beside hydtune, which runs it from its own directory; building hydtune builds it.
set_target_properties(hydtune-identify PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                  $<TARGET_FILE_DIR:hydtune>)
add_dependencies(hydtune hydtune-identify)
