# Deploy runtime: loads CONTROLLER.json once; Step allocates nothing and throws nothing.
add_library(hydtune_deploy STATIC runtime.cpp)
# Headers are included as "deploy/runtime.h" through hydtune_core's include directory (src/).
target_link_libraries(hydtune_deploy PUBLIC hydtune_core)
# A closed-loop demonstration on a simulated rig (README's worked example).
add_executable(hydtune_deploy_demo demo_main.cpp)
target_link_libraries(hydtune_deploy_demo PRIVATE hydtune_deploy CLI11::CLI11)
