# The deploy runtime's C ABI, shared library and installed prefix (docs/deploy-c-python.md).
# Each test has one tier label (tests/tiers.cmake). Under the sanitizers (no_sanitizer): not the
# tests that build a plain C program against the instrumented library, or load it into a plain
# python3.
set(CTL ${PROJECT_SOURCE_DIR}/tests/data/deploy_observer.controller.json)

# The C ABI against the C++ runtime, bit for bit (GoogleTest, linking both: the shared library
# hides its C++ symbols, so the two copies of the runtime do not meet).
add_executable(hydtune_c_abi_test c_abi_test.cpp)
target_link_libraries(hydtune_c_abi_test PRIVATE hydtune_deploy hydtune::runtime GTest::gtest_main)
target_compile_definitions(hydtune_c_abi_test PRIVATE HYDTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME deploy_c_abi COMMAND hydtune_c_abi_test)
set_tests_properties(deploy_c_abi PROPERTIES LABELS quick)

# A C99 program on the header, compiled by the C compiler, linking the shared and the static
# library in turn.
foreach(kind shared static)
  add_executable(hydtune_c_smoke_${kind} c_smoke.c)
  set_target_properties(hydtune_c_smoke_${kind} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                        C_EXTENSIONS OFF)
  target_compile_options(hydtune_c_smoke_${kind} PRIVATE -pedantic -Werror)
  target_link_libraries(hydtune_c_smoke_${kind} PRIVATE hydtune_runtime_${kind} m)
  if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")  # UBSan's C++ handlers: examples/CMakeLists.txt
    set_target_properties(hydtune_c_smoke_${kind} PROPERTIES LINKER_LANGUAGE CXX)
  endif()
  add_test(NAME deploy_c_smoke_${kind} COMMAND hydtune_c_smoke_${kind} ${CTL})
  set_tests_properties(deploy_c_smoke_${kind} PROPERTIES LABELS quick)
endforeach()

add_test(NAME deploy_runtime_symbols
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_runtime_symbols.sh
                 $<TARGET_FILE_DIR:hydtune_runtime_shared>)
set_tests_properties(deploy_runtime_symbols PROPERTIES LABELS quick)

# The installed prefix: pkg-config and find_package(hydtune) builds against it, no solver.
add_test(NAME deploy_install
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${CTL})
set_tests_properties(deploy_install PROPERTIES LABELS "quick;no_sanitizer")
# CPack's .deb holds the same files.
add_test(NAME deploy_deb
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy_deb PROPERTIES LABELS "slow;no_sanitizer")

# The C++ runtime's closed loops, recorded for the Python package and ctypes to replay.
add_executable(hydtune_deploy_record record_run.cpp)
target_link_libraries(hydtune_deploy_record PRIVATE hydtune_deploy)
target_compile_definitions(hydtune_deploy_record PRIVATE
                           HYDTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The Python package (src/python/CMakeLists.txt) with Debian's /usr/bin/python3.
if(TARGET hydtune_python)
  add_test(NAME deploy_python
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python_test.py
                   $<TARGET_FILE:hydtune_deploy_record> $<TARGET_FILE:hydtune> ${CTL}
                   ${PROJECT_SOURCE_DIR}/experiments/fig2_sine_6hz_rig.json
                   $<TARGET_FILE:hydtune_runtime_shared>)
  set_tests_properties(deploy_python PROPERTIES LABELS "quick;no_sanitizer"
                       ENVIRONMENT "PYTHONPATH=${HYDTUNE_PYTHON_BUILD_DIR}")
endif()

# The package's analyze, check, optimize and identify against the CLI pages' files, one test
# each (tests/deploy/python/, small inputs).
if(TARGET hydtune_python)
  set(HYDTUNE_PY_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/python)
  add_test(NAME deploy_python_analyze
           COMMAND ${Python3_EXECUTABLE} ${HYDTUNE_PY_TESTS}/analyze_test.py
                   $<TARGET_FILE:hydtune> ${CTL})
  add_test(NAME deploy_python_check
           COMMAND ${Python3_EXECUTABLE} ${HYDTUNE_PY_TESTS}/check_test.py
                   $<TARGET_FILE:hydtune> ${CTL})
  add_test(NAME deploy_python_optimize
           COMMAND ${Python3_EXECUTABLE} ${HYDTUNE_PY_TESTS}/optimize_test.py
                   $<TARGET_FILE:hydtune> ${PROJECT_SOURCE_DIR}/models/paper_rig.json)
  add_test(NAME deploy_python_identify
           COMMAND ${Python3_EXECUTABLE} ${HYDTUNE_PY_TESTS}/identify_test.py
                   $<TARGET_FILE:hydtune> ${PROJECT_SOURCE_DIR}/experiments/examples/identify)
  foreach(t analyze check optimize identify)
    set_tests_properties(deploy_python_${t} PROPERTIES LABELS "quick;no_sanitizer"
                         ENVIRONMENT "PYTHONPATH=${HYDTUNE_PYTHON_BUILD_DIR}:${HYDTUNE_PY_TESTS}")
  endforeach()
endif()

# The real-time loop example (examples/rt_loop.c): 10 s at the controller's 1 kHz on the
# simulated rig, with worked example 1's tuned file, in lockstep (the rig and t advance one
# period per cycle, so a stall of this shared machine does not run the rig open loop). It passes
# on the load settling, not on the deadlines: the watchdog trips only at 50 misses in a row (a
# machine shared with builds misses single deadlines; a hung loop misses them all).
add_test(NAME deploy_rt_loop
         COMMAND hydtune_rt_loop ${PROJECT_SOURCE_DIR}/experiments/tuned/tune_backstepping.controller.json
                 --seconds 10 --max-misses 50 --lockstep)
set_tests_properties(deploy_rt_loop PROPERTIES LABELS slow)
if(TARGET hydtune_python)
  add_test(NAME deploy_bode_example
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/bode.py ${CTL}
                   --hydtune $<TARGET_FILE:hydtune> --out ${CMAKE_CURRENT_BINARY_DIR}/bode.png)
  set_tests_properties(deploy_bode_example PROPERTIES LABELS quick)
endif()

# A GoogleTest program of this folder, linked with `libs` and the runtime, as CTest `name`
# (quick).
function(hydtune_deploy_gtest name source)
  add_executable(hydtune_${name}_test ${source})
  target_link_libraries(hydtune_${name}_test PRIVATE ${ARGN} hydtune::runtime GTest::gtest_main)
  target_compile_definitions(hydtune_${name}_test PRIVATE
                             HYDTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME deploy_${name} COMMAND hydtune_${name}_test)
  set_tests_properties(deploy_${name} PROPERTIES LABELS quick)
endfunction()

# The safe state (the file's "safe_state"): each fault bit injected, both choices.
hydtune_deploy_gtest(safe_state safe_state_test.cpp hydtune_io)
# The command in the valve's signal units (the file's "valve_signal"), C ABI and C++.
hydtune_deploy_gtest(valve_signal valve_signal_test.cpp hydtune_deploy)

# Every test here has one tier label too (tests/tiers.cmake).
hydtune_check_tiers()
