# Issue 11 (what real data and a careless user broke): the regression tests of segment, eval, mask,
# derive and the CLI's top-level handler (test_careless_inputs.py), and the round trip of every writer
# into every reader on the sample and on adversarial inputs (test_roundtrip.py).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME careless_inputs
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_careless_inputs.py $<TARGET_FILE_DIR:affordance>)
  set_tests_properties(careless_inputs PROPERTIES LABELS integration TIMEOUT 300)
  add_test(NAME roundtrip
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_roundtrip.py $<TARGET_FILE_DIR:affordance>
                   ${CMAKE_SOURCE_DIR})
  set_tests_properties(roundtrip PROPERTIES LABELS integration TIMEOUT 600)
endif()
