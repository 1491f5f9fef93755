# examples/: a real-time loop on the C ABI (rt_loop.c) and a Bode plot from Python (bode.py).
find_package(Threads REQUIRED)
add_executable(hydtune_rt_loop rt_loop.c)
set_target_properties(hydtune_rt_loop PROPERTIES C_STANDARD 99 C_EXTENSIONS ON)
target_link_libraries(hydtune_rt_loop PRIVATE hydtune::runtime Threads::Threads m)
# Under the sanitizers the runtime library carries UBSan's C++ checks (vptr), whose handlers are
# in the C++ half of UBSan's runtime, which only the C++ driver links.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set_target_properties(hydtune_rt_loop PROPERTIES LINKER_LANGUAGE CXX)
endif()
install(TARGETS hydtune_rt_loop RUNTIME DESTINATION bin COMPONENT examples)
install(FILES rt_loop.c bode.py DESTINATION share/hydtune/examples COMPONENT examples)
