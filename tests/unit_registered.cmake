# cmake -DBINARY=hydtune_unit_tests -DSUITES="A;B;..." -P unit_registered.cmake
# Fails when the unit binary has a GoogleTest suite that no CTest entry runs: the suites CTest
# registers come from a scan of the sources (tests/tiers.cmake), and a test written in a form the
# scan does not see (a macro, TEST_P) would otherwise never run.
cmake_minimum_required(VERSION 3.25)
execute_process(COMMAND ${BINARY} --gtest_list_tests OUTPUT_VARIABLE listing
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${BINARY} --gtest_list_tests exited ${rc}")
endif()
string(REPLACE "\n" ";" lines "${listing}")
set(missing)
set(count 0)
foreach(line ${lines})
  if(line MATCHES "^([A-Za-z0-9_/]+)\\.")
    math(EXPR count "${count} + 1")
    if(NOT CMAKE_MATCH_1 IN_LIST SUITES)
      list(APPEND missing ${CMAKE_MATCH_1})
    endif()
  endif()
endforeach()
if(missing)
  message(FATAL_ERROR "unit suites no CTest entry runs: ${missing} (tests/tiers.cmake scans "
                      "TEST( and TEST_F( at the start of a line)")
endif()
message(STATUS "all ${count} unit suites are registered")
