# The curated export (`affordance export` with a review decisions journal): which samples are kept, their
# masks in the four formats against numpy, the sidecar's decision fields, and the COCO / PNG round trips
# through `affordance import` (test_export_curated.py).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME export_curated_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_export_curated.py $<TARGET_FILE_DIR:affordance>)
  set_tests_properties(export_curated_cli PROPERTIES LABELS integration)
endif()
