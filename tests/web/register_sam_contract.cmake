# The browser bridge and the engine's SAM contract (tests/web/test_bridge_contract.js): bridge.js run in
# node against stand-ins feeds exactly the table's names (aff/sam_contract.h, written by the native
# build of web/studio/write_sam_contract.cpp) and spells none of them; the wasm bundle's
# sam_contract.json, when built, is byte-identical.
if(NOT EMSCRIPTEN AND AFF_NODE)
  add_executable(test_write_sam_contract ${CMAKE_SOURCE_DIR}/web/studio/write_sam_contract.cpp)
  target_link_libraries(test_write_sam_contract PRIVATE aff_engine)
  add_test(NAME web.bridge_contract
           COMMAND ${AFF_NODE} ${CMAKE_CURRENT_LIST_DIR}/test_bridge_contract.js ${CMAKE_SOURCE_DIR}/web/studio/bridge.js
                   $<TARGET_FILE:test_write_sam_contract> ${CMAKE_CURRENT_BINARY_DIR}/bridge_contract_tmp
                   ${CMAKE_SOURCE_DIR}/build/wasm/studio/sam_contract.json)
  set_tests_properties(web.bridge_contract PROPERTIES LABELS unit)
endif()
