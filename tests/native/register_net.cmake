# `affordance infer / judge / engine / rewrite` against a real local HTTP server process
# (openai_server.py, loopback only) with scripted answers and faults (test_net.py).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME net_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_net.py $<TARGET_FILE_DIR:affordance> ${CMAKE_SOURCE_DIR})
  set_tests_properties(net_cli PROPERTIES LABELS integration TIMEOUT 300)
endif()
