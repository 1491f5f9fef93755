# Test tiers (tests/CMakeLists.txt, docs/testing.md): the labels, the unit suites outside the
# quick tier, and the functions that register unit suites and JSON cases with their labels.
set(HYDTUNE_TIERS quick slow statistical regen browser CACHE INTERNAL "the test tiers")

# Unit suites ("Suite") and single unit tests ("Suite.Test") outside the quick tier, from
# CTestCostData.txt (Release, this project's 2-core machine): quick means a few seconds at most,
# slow up to a few minutes (the identification fits on generated logs).
set(HYDTUNE_UNIT_SLOW WrongModelTest IdentifyFourWay RightModelTest IdentifyTest)
set(HYDTUNE_UNIT_STATISTICAL)
# Slow under the sanitizers for tens of minutes; the same code runs there in the named tests.
#   WrongModelTest.FreeAuto*: 13 refits each (15 min under ASan); the same fits, score tests and
#     diagnostics run in WrongModelTest's other test and the identify cases.
#   IdentifyFourWay's default and dead-volume fits (170 s and 140 s under ASan): the residual,
#     Jacobian and covariance code of case.identify_four_way and its leakage and valve fits.
set(HYDTUNE_UNIT_NO_SANITIZER
    WrongModelTest.FreeAutoRecoversTheParameters WrongModelTest.FreeAutoOneStepRecordsTheSequence
    IdentifyFourWay.RecoversBetaFlowCoefficientAndFriction
    IdentifyFourWay.RecoversDeadVolumesWhenFreed)

# The tier of a unit suite or test NAME ("Suite" or "Suite.Test") into OUT.
function(hydtune_unit_label name out)
  set(label quick)
  if(name IN_LIST HYDTUNE_UNIT_SLOW)
    set(label slow)
  elseif(name IN_LIST HYDTUNE_UNIT_STATISTICAL)
    set(label statistical)
  endif()
  if(name IN_LIST HYDTUNE_UNIT_NO_SANITIZER)
    list(APPEND label no_sanitizer)
  endif()
  set(${out} "${label}" PARENT_SCOPE)
endfunction()

# The GoogleTest suites defined in SOURCES (TEST and TEST_F), in order, into OUT.
function(hydtune_unit_suites out)
  set(suites)
  foreach(src ${ARGN})
    file(STRINGS ${src} lines REGEX "^TEST(_F)?\\(")
    foreach(line ${lines})
      string(REGEX REPLACE "^TEST(_F)?\\( *([A-Za-z0-9_]+).*" "\\2" suite "${line}")
      list(APPEND suites ${suite})
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES suites)
  set(${out} "${suites}" PARENT_SCOPE)
endfunction()

# One CTest entry per suite of TARGET (unit.Suite), and one per single test listed in a tier
# table with a label other than its suite's (unit.Suite.Test, left out of the suite's entry).
# unit.registered fails if the binary has a suite no entry runs (a TEST form the scan missed).
function(hydtune_add_unit_suites target)
  hydtune_unit_suites(suites ${ARGN})
  set(singles ${HYDTUNE_UNIT_SLOW} ${HYDTUNE_UNIT_STATISTICAL} ${HYDTUNE_UNIT_NO_SANITIZER})
  list(FILTER singles INCLUDE REGEX "\\.")
  list(REMOVE_DUPLICATES singles)
  foreach(suite ${suites})
    set(excluded)
    foreach(single ${singles})
      if(single MATCHES "^${suite}\\.")
        list(APPEND excluded ${single})
        hydtune_unit_label(${single} label)
        add_test(NAME unit.${single} COMMAND ${target} --gtest_filter=${single})
        set_tests_properties(unit.${single} PROPERTIES LABELS "${label}" TIMEOUT 1800)
      endif()
    endforeach()
    set(filter "${suite}.*")
    if(excluded)
      list(JOIN excluded ":" negative)
      string(APPEND filter "-${negative}")
    endif()
    hydtune_unit_label(${suite} label)
    add_test(NAME unit.${suite} COMMAND ${target} --gtest_filter=${filter})
    set_tests_properties(unit.${suite} PROPERTIES LABELS "${label}" TIMEOUT 1800)
  endforeach()
  list(JOIN suites ";" suite_list)
  add_test(NAME unit.registered
           COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:${target}> "-DSUITES=${suite_list}"
                   -P ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/unit_registered.cmake)
  set_tests_properties(unit.registered PROPERTIES LABELS quick)
endfunction()

# A JSON case (tests/cases/NAME.json) as case.NAME, with the tiers its "labels" array names. A
# case whose command passes "--threads" reserves that many processors, so ctest -j2 does not run
# a second test beside it.
function(hydtune_add_case case_file)
  get_filename_component(case_name ${case_file} NAME_WE)
  file(READ ${case_file} content)
  string(JSON labels_json ERROR_VARIABLE err GET "${content}" labels)
  if(err)
    message(FATAL_ERROR "${case_file}: no \"labels\" array (expected e.g. \"labels\": "
                        "[\"quick\"]; tiers: ${HYDTUNE_TIERS}; tests/tiers.cmake)")
  endif()
  string(JSON n LENGTH "${labels_json}")
  set(labels)
  set(tiers 0)
  math(EXPR last "${n} - 1")
  foreach(i RANGE ${last})
    string(JSON label GET "${labels_json}" ${i})
    if(label IN_LIST HYDTUNE_TIERS)
      math(EXPR tiers "${tiers} + 1")
    elseif(NOT label STREQUAL "no_sanitizer")
      message(FATAL_ERROR "${case_file}: labels: unknown label \"${label}\" (expected one of "
                          "${HYDTUNE_TIERS}, and optionally no_sanitizer)")
    endif()
    list(APPEND labels ${label})
  endforeach()
  if(NOT tiers EQUAL 1)
    message(FATAL_ERROR "${case_file}: labels: expected exactly one tier of ${HYDTUNE_TIERS}")
  endif()
  add_test(NAME case.${case_name} COMMAND hydtune_case_runner ${case_file})
  set_tests_properties(case.${case_name} PROPERTIES TIMEOUT 1200 LABELS "${labels}")
  if(content MATCHES "\"--threads\", *\"([0-9]+)\"")
    set_tests_properties(case.${case_name} PROPERTIES PROCESSORS ${CMAKE_MATCH_1})
  endif()
endfunction()

# Fails the configure step if a test in this directory has no tier label, or more than one.
function(hydtune_check_tiers)
  get_property(tests DIRECTORY PROPERTY TESTS)
  foreach(t ${tests})
    get_test_property(${t} LABELS labels)
    set(tiers 0)
    foreach(label ${labels})
      if(label IN_LIST HYDTUNE_TIERS)
        math(EXPR tiers "${tiers} + 1")
      endif()
    endforeach()
    if(NOT tiers EQUAL 1)
      message(FATAL_ERROR "test ${t}: labels \"${labels}\": expected exactly one tier of "
                          "${HYDTUNE_TIERS} (tests/tiers.cmake)")
    endif()
  endforeach()
endfunction()
