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

# `affordance import` (coco, masks) and `affordance export` (coco, png, easyr1, reasonaff) on fixtures the
# test writes itself: hand-derived pycocotools polygon areas, holes as RLE, iscrowd counts, bad
# annotations, round trips, and a timed 10,000-annotation import (test_import_export.py).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME import_export_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_import_export.py $<TARGET_FILE_DIR:affordance>)
  set_tests_properties(import_export_cli PROPERTIES LABELS integration)
endif()

# The ONNX Runtime SAM / SAM 2 backend (test_ort_sam.cpp) and `affordance embed` (test_embed_cli.py),
# on tiny analytic models that tools/gen_test_models.py (Debian's python3-onnx) writes into the build
# folder as a build step. Registered only when cmake/onnxruntime.cmake found ONNX Runtime.
if(AFF_HAVE_ORT AND AFF_DEBIAN_PYTHON)
  execute_process(COMMAND ${AFF_DEBIAN_PYTHON} -c "import onnx" RESULT_VARIABLE aff_onnx_rc OUTPUT_QUIET ERROR_QUIET)
  if(aff_onnx_rc EQUAL 0)
    set(AFF_SAM_MODELS ${CMAKE_CURRENT_BINARY_DIR}/sam_models)
    set(aff_sam_model_files)
    foreach(m sam1_encoder sam2_encoder sam1_decoder sam1_decoder_single sam1_decoder_lowres sam2_decoder
              sam1_decoder_misnamed sam1_decoder_badshape sam2_decoder_misnamed sam2_decoder_badshape)
      list(APPEND aff_sam_model_files ${AFF_SAM_MODELS}/${m}.onnx)
    endforeach()
    add_custom_command(OUTPUT ${aff_sam_model_files}
                       COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_SOURCE_DIR}/tools/gen_test_models.py ${AFF_SAM_MODELS}
                       DEPENDS ${CMAKE_SOURCE_DIR}/tools/gen_test_models.py
                       COMMENT "Generating the SAM / SAM 2 test models (tools/gen_test_models.py)")
    add_custom_target(sam_test_models ALL DEPENDS ${aff_sam_model_files})

    add_executable(test_ort_sam test_ort_sam.cpp)
    target_link_libraries(test_ort_sam PRIVATE aff_native)
    target_include_directories(test_ort_sam PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_compile_definitions(test_ort_sam PRIVATE AFF_SAM_MODELS_DIR="${AFF_SAM_MODELS}"
                               AFF_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/ort_sam_tmp")
    target_compile_options(test_ort_sam PRIVATE -Wall -Wextra)
    add_dependencies(test_ort_sam sam_test_models)
    add_test(NAME ort_sam COMMAND test_ort_sam)
    set_tests_properties(ort_sam PROPERTIES LABELS integration)

    add_test(NAME embed_cli
             COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_embed_cli.py $<TARGET_FILE:affordance>
                     ${AFF_SAM_MODELS} ${CMAKE_CURRENT_BINARY_DIR}/embed_cli_tmp)
    set_tests_properties(embed_cli PROPERTIES LABELS integration)
  else()
    message(STATUS "python3-onnx is missing (run tools/setup.sh): the ort_sam and embed_cli tests are not registered")
  endif()
elseif(NOT AFF_HAVE_ORT)
  message(STATUS "ONNX Runtime not found (run tools/setup.sh): the ort_sam and embed_cli tests are not registered")
endif()

# `affordance import --from instructpart|agd20k|umd`, `affordance derive` and `affordance validate` on
# fixtures written in the documented layouts (test_importers.py; UMD .mat files by scipy and by hand),
# and the Hugging Face (ReasonAff) converter's core on fake rows (test_hf_converter.py).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME importers_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_importers.py $<TARGET_FILE_DIR:affordance>)
  set_tests_properties(importers_cli PROPERTIES LABELS integration)
  add_test(NAME hf_converter
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_hf_converter.py ${CMAKE_SOURCE_DIR}/tools
                   $<TARGET_FILE_DIR:affordance>)
  set_tests_properties(hf_converter PROPERTIES LABELS integration)
endif()

# `affordance segment` with GrabCut on the bundled sample and a drawn fixture (test_segment.py): output
# structure, eval on the output, clipping, bad input, resume, and a floor on GrabCut's IoU with GT prompts;
# with ONNX Runtime, also the SAM 2 path on the analytic test models (AFF_SAM_MODELS, set above when ONNX
# Runtime and python3-onnx are present).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME segment_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_segment.py $<TARGET_FILE_DIR:affordance> ${CMAKE_SOURCE_DIR}
                   "${AFF_SAM_MODELS}")
  set_tests_properties(segment_cli PROPERTIES LABELS integration)
endif()

# Suites of later features register themselves in register_<feature>.cmake beside this file.
file(GLOB aff_register_files ${CMAKE_CURRENT_SOURCE_DIR}/register_*.cmake)
foreach(f IN LISTS aff_register_files)
  include(${f})
endforeach()
