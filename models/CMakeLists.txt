# The plant physics: header-only, templated on the scalar type; depends on <cmath> only.
add_library(hydtune_models INTERFACE)
target_include_directories(hydtune_models INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(hydtune_models INTERFACE cxx_std_20)
