# The layer check (cmake/layers.cmake) must fail on planted violations and pass a clean layout: a scratch
# project (layers_fixture/) configured once per case by test_layers.cmake. Needs Ninja and a C compiler,
# builds nothing (a few seconds).
add_test(NAME cmake.layers
         COMMAND ${CMAKE_COMMAND} -DAFF_SOURCE_DIR=${CMAKE_SOURCE_DIR}
                 -DAFF_WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/layers_scratch -P ${CMAKE_CURRENT_SOURCE_DIR}/test_layers.cmake)
set_tests_properties(cmake.layers PROPERTIES LABELS unit)
