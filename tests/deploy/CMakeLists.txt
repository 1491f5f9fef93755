# The deploy runtime's C ABI, shared library and installed prefix (docs/deploy-c-python.md).
# Each test has one tier label (tests/tiers.cmake).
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
set_tests_properties(deploy_install PROPERTIES LABELS quick)
# CPack's .deb holds the same files.
add_test(NAME deploy_deb
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy_deb PROPERTIES LABELS quick)
