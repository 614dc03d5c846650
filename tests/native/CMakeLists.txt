# CLI integration tests: the real `affordance` binary on real files, checked against an
# independent numpy reference (coco_ref.py). Needs Debian's /usr/bin/python3 with python3-numpy.
find_program(AFF_DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(AFF_DEBIAN_PYTHON)
  add_test(NAME cli_integration
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py $<TARGET_FILE_DIR:affordance>)
  set_tests_properties(cli_integration PROPERTIES LABELS integration)
else()
  message(WARNING "/usr/bin/python3 not found: the CLI integration tests are not registered (run tools/setup.sh)")
endif()

if(TARGET gen_sample)
  add_test(NAME sample_is_generated
           COMMAND ${CMAKE_COMMAND} -DGEN=$<TARGET_FILE:gen_sample> -DSAMPLE=${CMAKE_SOURCE_DIR}/assets/sample
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/sample_check -P ${CMAKE_CURRENT_SOURCE_DIR}/check_sample.cmake)
  set_tests_properties(sample_is_generated PROPERTIES LABELS golden)
endif()

# word2vec readers against the real gensim (Debian's python3-gensim): test_vectors.py writes files with
# gensim and compares gensim's similarities with what vectors_probe (the engine's) prints.
add_executable(vectors_probe vectors_probe.cpp)
target_link_libraries(vectors_probe PRIVATE aff_native)
if(AFF_DEBIAN_PYTHON)
  add_test(NAME vectors_gensim
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_vectors.py $<TARGET_FILE:vectors_probe>)
  set_tests_properties(vectors_gensim PROPERTIES LABELS integration)
endif()

# The reward: `affordance reward` on a JSONL of real and constructed responses, hand-expected terms and
# numpy GRPO advantages (test_reward_cli.py); the affordance_reward Python module against the CLI's
# numbers (test_python_module.py, given the module folder and the CLI's folder).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME reward_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_reward_cli.py $<TARGET_FILE_DIR:affordance>)
  set_tests_properties(reward_cli PROPERTIES LABELS integration)
  if(TARGET affordance_reward)
    add_test(NAME python_module
             COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_python_module.py ${CMAKE_BINARY_DIR}/python
                     $<TARGET_FILE_DIR:affordance>)
    set_tests_properties(python_module PROPERTIES LABELS integration)
    add_test(NAME easyr1_adapter
             COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_easyr1_adapter.py ${CMAKE_BINARY_DIR}/python)
    set_tests_properties(easyr1_adapter PROPERTIES LABELS integration)
  else()
    message(STATUS "affordance_reward Python module not built: the python_module test is not registered")
  endif()
endif()
