# Issue 11, the import half (test_import_fixes.py): COCO polygons outside the image against a Python
# transcription of pycocotools' rleFrPoly, JPEG / PNG / label-map masks against Pillow and numpy, the
# --out checks and clean-up of a failed import, relative image links, InstructPart and UMD counters.
if(AFF_DEBIAN_PYTHON)
  add_test(NAME import_fixes_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_import_fixes.py $<TARGET_FILE_DIR:affordance>)
  set_tests_properties(import_fixes_cli PROPERTIES LABELS integration TIMEOUT 180)
endif()
