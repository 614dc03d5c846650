# The repository stands alone (test_selfcontained.py): no tracked file points outside the repository for
# its facts, and every citation of docs/reference/ names a page and section that exist. Walks the tree
# when git is absent; needs no build.
if(AFF_DEBIAN_PYTHON)
  add_test(NAME selfcontained
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_selfcontained.py ${CMAKE_SOURCE_DIR})
  set_tests_properties(selfcontained PROPERTIES LABELS unit)
endif()
