# The engine loop runs the segment and eval tasks in-process (native/tasks/): no child process under
# strace, and the steps' files equal the commands' own (test_engine_inprocess.py).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME engine_inprocess
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_engine_inprocess.py $<TARGET_FILE_DIR:affordance> ${CMAKE_SOURCE_DIR})
  set_tests_properties(engine_inprocess PROPERTIES LABELS integration TIMEOUT 300)
endif()
