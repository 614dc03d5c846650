# `affordance review` (test_review_server.py): the real server on a copy of the sample, every endpoint,
# the journal under kill -9 and two concurrent servers, tokens, bad posts, static files, SAM embeddings
# with the tiny test models (when ONNX Runtime and python3-onnx made them), the export, and the native
# window under xvfb-run (skipped with a message when the build has no window or xvfb-run is missing).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME review_server
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_review_server.py $<TARGET_FILE_DIR:affordance>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/review_server_tmp "${AFF_SAM_MODELS}")
  set_tests_properties(review_server PROPERTIES LABELS integration TIMEOUT 300)
endif()

# The native window's host (test_native_host.cpp): HTTP through its worker pool to an in-process server,
# callbacks only inside poll(), and SAM 2's decoder in ONNX Runtime on the served embedding (the analytic
# test models). Built when the window is (the studio UI target exists) and the SAM test models are made.
if(TARGET aff_studio AND AFF_HAVE_ORT AND AFF_SAM_MODELS)
  add_executable(test_native_host test_native_host.cpp)
  target_link_libraries(test_native_host PRIVATE aff_review)
  target_include_directories(test_native_host PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/shared)
  target_include_directories(test_native_host SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
  target_compile_definitions(test_native_host PRIVATE AFF_SAM_MODELS_DIR="${AFF_SAM_MODELS}"
                             AFF_SOURCE_DIR="${CMAKE_SOURCE_DIR}" AFF_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/native_host_tmp")
  target_compile_options(test_native_host PRIVATE -Wall -Wextra)
  add_dependencies(test_native_host sam_test_models)
  add_test(NAME native_host COMMAND test_native_host)
  set_tests_properties(native_host PROPERTIES LABELS integration TIMEOUT 120)
endif()
