# Tuning: the sampled-data stability check, the robustness runs and the controller file
# (hydtune_tune), and the NLopt search over them (hydtune_tune_search, tune/search.cpp).
# Sits between core and the CLI; must not depend on identify/. `hydtune check` links only
# hydtune_tune: checking gains needs no optimizer.
find_package(Threads REQUIRED)
file(GLOB HYDTUNE_TUNE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM HYDTUNE_TUNE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/search.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/excite_search.cpp)
add_library(hydtune_tune STATIC ${HYDTUNE_TUNE_SOURCES})
target_include_directories(hydtune_tune PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hydtune_tune PUBLIC hydtune_io_sim Threads::Threads)
# excite's design search (excite_search.cpp) is the other NLopt user.
add_library(hydtune_tune_search STATIC ${CMAKE_CURRENT_SOURCE_DIR}/search.cpp
                                       ${CMAKE_CURRENT_SOURCE_DIR}/excite_search.cpp)
target_link_libraries(hydtune_tune_search PUBLIC hydtune_tune NLopt::nlopt)
target_link_libraries(hydtune PRIVATE hydtune_tune)
add_executable(hydtune-optimize ${HYDTUNE_OPTIMIZE_CLI_SOURCES})
target_link_libraries(hydtune-optimize PRIVATE hydtune_tune_search hydtune_cli_common)
hydtune_quick_start(hydtune-optimize)
# Beside hydtune, which runs it from its own directory; building hydtune builds it.
set_target_properties(hydtune-optimize PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                  $<TARGET_FILE_DIR:hydtune>)
add_dependencies(hydtune hydtune-optimize)
