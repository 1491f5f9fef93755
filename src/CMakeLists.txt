# The floors as targets (docs/architecture.md); each links only what is below it.
#   hydtune_core    signals, sensors, controllers, observers, the plant's physical domain
#                   (CheckPlant) and its variations, and the plain types the tuner's results
#                   travel in: models + Eigen, no solvers, no files
#   hydtune_sim     integrators (SUNDIALS), closed-loop simulation, replay, metrics
#   hydtune_io      file formats a rig program needs: JSON with units, plant and controller
#                   files, CSV logs, hashes; no solvers
#   hydtune_io_sim  file formats over the simulator: experiment and tune files (a tune's
#                   scenarios are experiment runs) and their outputs, plots
set(CORE ${CMAKE_CURRENT_SOURCE_DIR}/core)
set(IO ${CMAKE_CURRENT_SOURCE_DIR}/io)
set(HYDTUNE_SIM_SOURCES ${CORE}/integrators.cpp ${CORE}/simulate.cpp ${CORE}/replay.cpp
                        ${CORE}/metrics.cpp)
set(HYDTUNE_IO_SIM_SOURCES ${IO}/experiment.cpp ${IO}/replay_file.cpp ${IO}/plot.cpp
                           ${IO}/metrics_json.cpp ${IO}/claims.cpp ${IO}/report.cpp
                           ${IO}/simulate_report.cpp ${IO}/trace_stream.cpp ${IO}/tune_file.cpp
                           ${IO}/identified_plant.cpp)
file(GLOB HYDTUNE_CORE_SOURCES CONFIGURE_DEPENDS ${CORE}/*.cpp)
list(REMOVE_ITEM HYDTUNE_CORE_SOURCES ${HYDTUNE_SIM_SOURCES})
file(GLOB HYDTUNE_IO_SOURCES CONFIGURE_DEPENDS ${IO}/*.cpp)
list(REMOVE_ITEM HYDTUNE_IO_SOURCES ${HYDTUNE_IO_SIM_SOURCES})

add_library(hydtune_core STATIC ${HYDTUNE_CORE_SOURCES})
target_include_directories(hydtune_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hydtune_core PUBLIC hydtune_models Eigen3::Eigen)
target_compile_definitions(hydtune_core PUBLIC HYDTUNE_VERSION="${PROJECT_VERSION}")

add_library(hydtune_sim STATIC ${HYDTUNE_SIM_SOURCES})
target_link_libraries(hydtune_sim
  PUBLIC hydtune_core
  PRIVATE SUNDIALS::cvode_static SUNDIALS::arkode_static SUNDIALS::nvecserial_static
          SUNDIALS::sunmatrixdense_static SUNDIALS::sunlinsoldense_static)

add_library(hydtune_io STATIC ${HYDTUNE_IO_SOURCES})
target_link_libraries(hydtune_io PUBLIC hydtune_core nlohmann_json::nlohmann_json)

add_library(hydtune_io_sim STATIC ${HYDTUNE_IO_SIM_SOURCES})
find_package(Threads REQUIRED)
target_link_libraries(hydtune_io_sim PUBLIC hydtune_io hydtune_sim Threads::Threads)

# The command line: `hydtune` has every subcommand but identify and optimize, which are
# `hydtune-identify` (identify/CMakeLists.txt) and `hydtune-optimize` (tune/CMakeLists.txt), so
# that Ceres' and NLopt's libraries load only for them (cli/app.h).
set(CLI ${CMAKE_CURRENT_SOURCE_DIR}/cli)
add_library(hydtune_cli_common STATIC ${CLI}/app.cpp ${CLI}/interrupt.cpp)
target_link_libraries(hydtune_cli_common PUBLIC hydtune_core CLI11::CLI11)
file(GLOB HYDTUNE_CLI_SOURCES CONFIGURE_DEPENDS ${CLI}/*.cpp)
set(HYDTUNE_IDENTIFY_CLI_SOURCES ${CLI}/identify.cpp ${CLI}/identify_report.cpp
                                 ${CLI}/identify_main.cpp PARENT_SCOPE)
# excite designs with NLopt, so it runs in hydtune-optimize too; it reads the controller file as
# check does (controller_inputs.cpp, compiled into both executables).
set(HYDTUNE_OPTIMIZE_CLI_SOURCES ${CLI}/optimize.cpp ${CLI}/optimize_report.cpp
                                 ${CLI}/optimize_main.cpp ${CLI}/excite.cpp ${CLI}/excite_report.cpp
                                 ${CLI}/controller_inputs.cpp PARENT_SCOPE)
list(REMOVE_ITEM HYDTUNE_CLI_SOURCES ${CLI}/identify.cpp ${CLI}/identify_report.cpp
     ${CLI}/identify_main.cpp ${CLI}/optimize.cpp ${CLI}/optimize_report.cpp
     ${CLI}/optimize_main.cpp ${CLI}/excite.cpp ${CLI}/excite_report.cpp ${CLI}/app.cpp
     ${CLI}/interrupt.cpp)
add_executable(hydtune ${HYDTUNE_CLI_SOURCES})
target_link_libraries(hydtune PRIVATE hydtune_io_sim hydtune_cli_common)
# A quick start for hydtune and hydtune-optimize (docs/benchmarks.md): static SUNDIALS (above) and
# C++ runtime, a fixed load address (no PIE: its few thousand relocations cost 0.6 ms of every
# start) and only the shared libraries a program calls (--as-needed: hydtune-optimize then loads
# NLopt, libm and libc; hydtune, below, none). Not under the sanitizers, whose runtimes expect the
# shared C++ library and PIE.
function(hydtune_quick_start target)
  if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
    target_link_options(${target} PRIVATE -static-libstdc++ -static-libgcc -no-pie
                                          -Wl,--as-needed)
  endif()
endfunction()
hydtune_quick_start(hydtune)
# hydtune links no shared library at all (NLopt is only in hydtune-optimize, tune/CMakeLists.txt):
# no dynamic loader, and none of libc's and libm's pages to map. On this project's VMs a first
# touch of a page costs 10-20 us, and a 10 s simulate went from 15.8 to 11.6 ms (median of 50).
# glibc's static caveats (NSS, iconv, dlopen) do not apply: hydtune calls none of them, and the
# link would warn if it did.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  target_link_options(hydtune PRIVATE -static)
endif()
