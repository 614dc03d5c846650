# The reasoner (issue 12), ref side: the NumPy reference of Qwen2.5-VL and the checkpoint generator
# checked against closed forms, brute force and torch's own operators (tests/reasoner/test_qwen_ref.py);
# `affordance model forward|generate` against that reference on tiny checkpoints written into the build
# tree (test_reasoner.py; it skips, saying why, when the CLI was built without libtorch).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME reasoner_reference
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_SOURCE_DIR}/tests/reasoner/test_qwen_ref.py ${CMAKE_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/reasoner_reference_tmp)
  set_tests_properties(reasoner_reference PROPERTIES LABELS unit TIMEOUT 300)
  add_test(NAME reasoner_parity
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_reasoner.py $<TARGET_FILE:affordance>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/reasoner_parity_tmp)
  set_tests_properties(reasoner_parity PROPERTIES LABELS integration TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()

# The model alone (native/reasoner/qwen_model through reasoner_probe) against the reference, on ids and
# pixel values the reference makes: checks the libtorch model apart from the tokenizer and image processor
# (test_reasoner_model.py). Needs the real aff_reasoner (libtorch found).
if(AFF_DEBIAN_PYTHON AND TARGET aff_reasoner)
  get_target_property(aff_reasoner_defs aff_reasoner INTERFACE_COMPILE_DEFINITIONS)
  if("AFF_HAVE_TORCH=1" IN_LIST aff_reasoner_defs)
    add_executable(reasoner_probe reasoner_probe.cpp)
    target_link_libraries(reasoner_probe PRIVATE aff_reasoner)
    target_include_directories(reasoner_probe SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
    add_test(NAME reasoner_model_parity
             COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_reasoner_model.py $<TARGET_FILE:reasoner_probe>
                     ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/reasoner_model_tmp)
    set_tests_properties(reasoner_model_parity PROPERTIES LABELS integration TIMEOUT 600)
  endif()
endif()

# `affordance preprocess` bit for bit against the reference's processor, `affordance tokenize --chat`
# against its BPE encoder on a tiny tokenizer.json (test_reasoner_inputs.py; skips without `preprocess`).
if(AFF_DEBIAN_PYTHON)
  add_test(NAME reasoner_inputs
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_reasoner_inputs.py $<TARGET_FILE:affordance>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/reasoner_inputs_tmp
                   $<$<TARGET_EXISTS:tokenizer_probe>:$<TARGET_FILE:tokenizer_probe>>)
  set_tests_properties(reasoner_inputs PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()

# model side: `affordance model info|forward|generate` machinery and errors (test_model_cli.py): KV cache ==
# recompute, batched == one by one, seeded sampling, bf16 on CPU, bad checkpoints/images/prompts named.
if(AFF_DEBIAN_PYTHON)
  add_test(NAME reasoner_model_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_model_cli.py $<TARGET_FILE:affordance>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/reasoner_model_cli_tmp)
  set_tests_properties(reasoner_model_cli PROPERTIES LABELS integration TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
