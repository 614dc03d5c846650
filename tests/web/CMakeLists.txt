# Native vs wasm comparison: needs the wasm build (tools/build.sh wasm -> build/wasm) beside this one.
set(AFF_WASM_ENGINE_JS ${CMAKE_SOURCE_DIR}/build/wasm/bin/affordance_engine.js CACHE FILEPATH
    "The wasm engine module the comparison test loads")
find_program(AFF_NODE node)
if(AFF_NODE)
  add_test(NAME native_vs_wasm
           COMMAND ${AFF_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/compare_native_wasm.js $<TARGET_FILE:affordance>
                   ${AFF_WASM_ENGINE_JS} ${CMAKE_SOURCE_DIR}/assets/sample)
  set_tests_properties(native_vs_wasm PROPERTIES LABELS golden)
endif()

# Suites of later features register themselves in register_<feature>.cmake beside this file.
file(GLOB aff_register_files ${CMAKE_CURRENT_SOURCE_DIR}/register_*.cmake)
foreach(f IN LISTS aff_register_files)
  include(${f})
endforeach()
