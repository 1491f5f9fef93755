# Deploy runtime: loads CONTROLLER.json once; Step allocates nothing and throws nothing.
add_library(hydtune_deploy STATIC runtime.cpp)
# Headers are included as "deploy/runtime.h" through hydtune_core's include directory (src/).
target_link_libraries(hydtune_deploy PUBLIC hydtune_core)
