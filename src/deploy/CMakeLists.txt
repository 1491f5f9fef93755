# Deploy runtime: loads CONTROLLER.json once; Step allocates nothing and throws nothing. It links
# the controllers (hydtune_core) and the controller-file reader (hydtune_io) only: no SUNDIALS,
# Ceres or NLopt (docs/architecture.md: the link line of a rig program).
add_library(hydtune_deploy STATIC runtime.cpp)
target_link_libraries(hydtune_deploy PUBLIC hydtune_io)
# A closed-loop demonstration on a simulated rig (docs/deployment.md); the rig is the
# plant's fixed-step RK4, so the demo links no solver either.
add_executable(hydtune_deploy_demo demo_main.cpp)
target_link_libraries(hydtune_deploy_demo PRIVATE hydtune_deploy CLI11::CLI11)
