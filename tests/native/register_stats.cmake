# `affordance stats` (test_stats.py): the bundled sample and a generated two-split dataset with rewritten
# instructions (original_instruction) and --original; every number recomputed with numpy, the SVGs parsed
# as XML (one violin and one box per series), the CSV read back, bad input.
if(AFF_DEBIAN_PYTHON)
  add_test(NAME stats_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_stats.py $<TARGET_FILE_DIR:affordance>
                   ${CMAKE_SOURCE_DIR})
  set_tests_properties(stats_cli PROPERTIES LABELS integration TIMEOUT 120)
endif()
