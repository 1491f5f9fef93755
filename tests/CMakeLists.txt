# Test tiers (docs/testing.md). Every CTest test carries exactly one tier label:
#   quick        seconds each; scripts/test.sh runs it in Release and under the sanitizers
#   slow         up to a few minutes each in Release; scripts/test.sh runs it in Release
#   statistical  many seeds of a fit or a Monte Carlo: coverage figures, not single facts
#   regen        regenerates committed outputs (full worked tunes, the golden files)
#   browser      opens a report in headless Chromium
# scripts/test.sh --full runs every tier, and quick and slow under the sanitizers, except the
# tests also labelled no_sanitizer: those whose sanitizer run would take tens of minutes while
# the same code runs there in another test (each says which).
include(tiers.cmake)

# GoogleTest units: one executable. CTest runs it once per suite (--gtest_filter=Suite.*), so a
# suite's SetUpTestSuite fixture runs once; each process gets its own scratch folder
# (unit/main.cpp). A single test whose tier differs from its suite's runs as its own entry.
file(GLOB HYDTUNE_UNIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
add_executable(hydtune_unit_tests unit/main.cpp unit/test_paths.cpp ${HYDTUNE_UNIT_SOURCES})
target_link_libraries(hydtune_unit_tests PRIVATE hydtune_io_sim GTest::gtest)
target_link_libraries(hydtune_unit_tests PRIVATE hydtune_identify)
target_link_libraries(hydtune_unit_tests PRIVATE hydtune_tune_search hydtune_deploy)
# The paths are definitions of one unit only (unit/test_paths.h), so that a clone elsewhere hits
# ccache on every other test unit.
set_source_files_properties(unit/test_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "HYDTUNE_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";HYDTUNE_BINARY=\"$<TARGET_FILE:hydtune>\"")
add_dependencies(hydtune_unit_tests hydtune)
hydtune_add_unit_suites(hydtune_unit_tests ${HYDTUNE_UNIT_SOURCES})

# JSON-driven cases: every tests/cases/*.json is its own CTest test (adding a case is adding a
# file; CONFIGURE_DEPENDS re-globs on the next build).
add_executable(hydtune_case_runner runner/case_runner.cpp)
target_link_libraries(hydtune_case_runner PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(hydtune_case_runner PRIVATE
  HYDTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HYDTUNE_BINARY="$<TARGET_FILE:hydtune>")
add_dependencies(hydtune_case_runner hydtune)
file(GLOB HYDTUNE_CASES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cases/*.json)
# Each case file names its tier(s) in "labels" (tiers.cmake); a case whose command runs
# "--threads" N reserves N processors.
foreach(case_file ${HYDTUNE_CASES})
  hydtune_add_case(${case_file})
endforeach()

# Benchmarks: built (not under the sanitizers: HYDTUNE_BENCHMARKS), not run by CTest.
if(HYDTUNE_BENCHMARKS)
  file(GLOB HYDTUNE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
  foreach(bench_src ${HYDTUNE_BENCH_SOURCES})
    get_filename_component(bench_name ${bench_src} NAME_WE)
    add_executable(${bench_name} ${bench_src})
    target_link_libraries(${bench_name} PRIVATE hydtune_io_sim benchmark::benchmark)
    if(bench_name STREQUAL "tune_bench")
      target_link_libraries(${bench_name} PRIVATE hydtune_tune)
    endif()
    target_compile_definitions(${bench_name} PRIVATE HYDTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
  if(TARGET identify_bench)
    target_link_libraries(identify_bench PRIVATE hydtune_identify)
  endif()
endif()

# libFuzzer targets, one per parser (scripts/fuzz.sh; the "fuzz" preset compiles everything with
# -fsanitize=fuzzer-no-link,address,undefined so hydtune_core is coverage-instrumented).
if(HYDTUNE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HYDTUNE_FUZZ needs clang (libFuzzer): cmake --preset sanitize")
  endif()
  set(HYDTUNE_FUZZ_TARGETS fuzz_plant fuzz_experiment fuzz_column_map fuzz_log)
  foreach(fuzz_target ${HYDTUNE_FUZZ_TARGETS})
    add_executable(${fuzz_target} fuzz/${fuzz_target}.cpp)
    target_link_libraries(${fuzz_target} PRIVATE hydtune_io_sim)
    target_compile_definitions(${fuzz_target} PRIVATE HYDTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(${fuzz_target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${fuzz_target} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  add_custom_target(fuzz_targets DEPENDS ${HYDTUNE_FUZZ_TARGETS})
  # The corpora (seeds and regression-* reproducers) replayed as tests: each input runs once
  # through its parser under the sanitizers (libFuzzer's reproduce mode, files as arguments).
  foreach(fuzz_target ${HYDTUNE_FUZZ_TARGETS})
    file(GLOB corpus_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${fuzz_target}/*)
    add_test(NAME fuzz_replay.${fuzz_target} COMMAND ${fuzz_target} ${corpus_files})
    set_tests_properties(fuzz_replay.${fuzz_target} PROPERTIES LABELS quick TIMEOUT 600)
  endforeach()
endif()

# The deploy demo closes the loop through the runtime on the identification example's true
# plant: it must run fault-free and settle both steps. A rig measures no velocities, so the
# runtime refuses the committed idealised tunes (their laws read v); tests/data's hand-written
# file has tune_identified_ideal's gains and identified model on an observer.
# The demo on the rig defaults (sensor noise, an unmodelled 0.5 ms valve delay): the PD
# baseline settles; the idealised gains on an observer settle only with exact sensors and no
# delay (deploy_demo_ideal), and do not on the rig defaults (deploy_demo_rig_backstepping,
# docs/getting-started.md); the rig-tuned gains do (deploy_demo_rig_tuned).
add_test(NAME deploy_demo COMMAND hydtune_deploy_demo
         ${CMAKE_SOURCE_DIR}/tests/data/deploy_observer.controller.json
         ${CMAKE_SOURCE_DIR}/experiments/examples/identify/true_plant.json --rate-limit 0.5
         --use pd_baseline)
set_tests_properties(deploy_demo PROPERTIES LABELS quick
  PASS_REGULAR_EXPRESSION "faults 0,"
  FAIL_REGULAR_EXPRESSION "never")
# A four_way rig (p_a, p_b in place of p_c): the four-way tune's PD baseline, from its file's
# plant block.
add_test(NAME deploy_demo_four_way COMMAND hydtune_deploy_demo
         ${CMAKE_SOURCE_DIR}/experiments/tuned/tune_four_way.controller.json
         ${CMAKE_SOURCE_DIR}/models/four_way_example.json --rate-limit 0.5 --use pd_baseline)
set_tests_properties(deploy_demo_four_way PROPERTIES LABELS quick
  PASS_REGULAR_EXPRESSION "faults 0,"
  FAIL_REGULAR_EXPRESSION "never")
# The same rig with the tune's backstepping on its two-pressure observer (x 1 um, each chamber
# 10 kPa, 0.5 ms valve delay the law does not know).
add_test(NAME deploy_demo_four_way_backstepping COMMAND hydtune_deploy_demo
         ${CMAKE_SOURCE_DIR}/experiments/tuned/tune_four_way.controller.json
         ${CMAKE_SOURCE_DIR}/models/four_way_example.json --rate-limit 0.5)
set_tests_properties(deploy_demo_four_way_backstepping PROPERTIES LABELS quick
  PASS_REGULAR_EXPRESSION "faults 0,"
  FAIL_REGULAR_EXPRESSION "never")
add_test(NAME deploy_demo_ideal COMMAND hydtune_deploy_demo
         ${CMAKE_SOURCE_DIR}/tests/data/deploy_observer.controller.json
         ${CMAKE_SOURCE_DIR}/experiments/examples/identify/true_plant.json --rate-limit 0.5
         --noise 0 --delay 0)
set_tests_properties(deploy_demo_ideal PROPERTIES LABELS quick
  PASS_REGULAR_EXPRESSION "faults 0,"
  FAIL_REGULAR_EXPRESSION "never")
add_test(NAME deploy_demo_rig_backstepping COMMAND hydtune_deploy_demo
         ${CMAKE_SOURCE_DIR}/tests/data/deploy_observer.controller.json
         ${CMAKE_SOURCE_DIR}/experiments/examples/identify/true_plant.json --rate-limit 0.5)
set_tests_properties(deploy_demo_rig_backstepping PROPERTIES LABELS quick
  PASS_REGULAR_EXPRESSION "never")
# Worked example 2 tuned under rig conditions (experiments/examples/tune_identified.json): the
# backstepping on its observer settles on the same rig defaults (noise, 0.5 ms delay).
add_test(NAME deploy_demo_rig_tuned COMMAND hydtune_deploy_demo
         ${CMAKE_SOURCE_DIR}/experiments/tuned/tune_identified.controller.json
         ${CMAKE_SOURCE_DIR}/experiments/examples/identify/true_plant.json --rate-limit 0.5)
set_tests_properties(deploy_demo_rig_tuned PROPERTIES LABELS quick
  PASS_REGULAR_EXPRESSION "faults 0,"
  FAIL_REGULAR_EXPRESSION "never")

# Every committed output, regenerated and compared byte for byte (scripts/golden.sh): each
# experiment's metrics.json and run CSVs, identified.json and the tuned controllers. Release only
# (labelled regen): the tunes' maxtime stop can cut them short under the sanitizers.
# One test per part, so that ctest -j spreads them over the cores; a tune's optimize uses every
# core (PROCESSORS 2).
foreach(golden_part simulate identify tune:tune_backstepping_ideal tune:tune_identified_ideal
        tune:tune_backstepping tune:tune_identified tune:tune_four_way)
  string(REPLACE "tune:" "" golden_name "${golden_part}")
  add_test(NAME golden.${golden_name}
           COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/golden.sh check $<TARGET_FILE:hydtune>
                   ${golden_part})
  set_tests_properties(golden.${golden_name} PROPERTIES TIMEOUT 2400 LABELS regen
    PASS_REGULAR_EXPRESSION "byte-identical")
  if(golden_part MATCHES "^tune:")
    set_tests_properties(golden.${golden_name} PROPERTIES PROCESSORS 2)
  endif()
endforeach()

# The HTML reports (tests/report/check_report.sh): each command's report on a small input is
# written, self-contained (no script, no outside resource), has its tables and inline SVGs, still
# has its tables with a note per plot under --no-plots, and is absent under --no-report; the
# browser half has headless Chromium parse it (--dump-dom) and take a screenshot, and is skipped
# (exit 77) where chromium is not installed (scripts/install-deps.sh installs it).
foreach(report_kind simulate identify optimize analyze)
  add_test(NAME report.${report_kind}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report/check_report.sh static ${report_kind}
                   $<TARGET_FILE:hydtune> ${PROJECT_SOURCE_DIR})
  add_test(NAME report_browser.${report_kind}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report/check_report.sh browser ${report_kind}
                   $<TARGET_FILE:hydtune> ${PROJECT_SOURCE_DIR})
  set(report_tier slow)  # simulate, identify and optimize run their command: 15-30 s
  if(report_kind STREQUAL "analyze")
    set(report_tier quick)
  endif()
  set_tests_properties(report.${report_kind} PROPERTIES TIMEOUT 600 LABELS ${report_tier})
  set_tests_properties(report_browser.${report_kind} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
                       LABELS browser)
endforeach()

# The house rules as tests: no product function over 80 lines (scripts/function_lengths.py), and
# no tracker numbers (the word issue and a number) in the product, its files or its docs; history is CHANGELOG.md.
find_program(HYDTUNE_PYTHON3 NAMES python3 REQUIRED)
add_test(NAME house.function_lengths
         COMMAND ${HYDTUNE_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/function_lengths.py 80
                 src models identify tune examples
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME house.no_tracker_numbers
         COMMAND sh -c "! grep -rnIE '[Ii]ssues? [0-9]+|[Ii]ssue #[0-9]+' --exclude-dir='build*' --exclude=CHANGELOG.md src models identify tune experiments examples scripts tests docs README.md CMakeLists.txt"
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(house.function_lengths house.no_tracker_numbers PROPERTIES LABELS quick)

hydtune_check_tiers()
