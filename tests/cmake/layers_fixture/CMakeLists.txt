# A scratch project laid out like the repository (engine/ shared/ native/ web/), configured by
# tests/cmake/test_layers.cmake with -DAFF_PLANT=<case> to plant one violation of cmake/layers.cmake's
# rules (or none). Nothing is built: the check runs at configure time.
cmake_minimum_required(VERSION 3.20)
project(layers_fixture LANGUAGES C)
set(AFF_PLANT "none" CACHE STRING "the violation to plant")
add_subdirectory(engine)
add_subdirectory(shared)
add_subdirectory(native)
add_subdirectory(web)
include(${AFF_LAYERS_CMAKE})
aff_layers_check(${CMAKE_CURRENT_SOURCE_DIR})
