# Tests: one executable per module, registered with CTest and labelled (unit, golden, integration,
# browser). The engine tests build everywhere and run natively and, under Emscripten, through node
# (CMAKE_CROSSCOMPILING_EMULATOR, set by the wasm preset).
add_subdirectory(engine)
if(NOT EMSCRIPTEN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/native/CMakeLists.txt)
  add_subdirectory(native)
endif()
if(NOT EMSCRIPTEN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/CMakeLists.txt)
  add_subdirectory(web)
endif()
# The studio's UI logic (shared/studio), natively, when Dear ImGui is built.
if(TARGET aff_studio AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/shared/CMakeLists.txt)
  add_subdirectory(shared)
endif()
# The layer check (cmake/layers.cmake) on a scratch project with planted violations (natively: the check
# is the same CMake code in both builds).
if(NOT EMSCRIPTEN)
  add_subdirectory(cmake)
endif()
include(${CMAKE_SOURCE_DIR}/cmake/sanitizers.cmake)  # sanitizer builds: runtime options for every test
