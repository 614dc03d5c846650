# native/io/npy.h against numpy (test_npy.py with npy_probe): float32 / int64 files numpy.load reads
# bit-exactly, numpy-written files read back, errors naming the file.
add_executable(npy_probe npy_probe.cpp)
target_link_libraries(npy_probe PRIVATE aff_native)
target_compile_options(npy_probe PRIVATE -Wall -Wextra)
if(AFF_DEBIAN_PYTHON)
  add_test(NAME npy_numpy COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_npy.py $<TARGET_FILE:npy_probe>)
  set_tests_properties(npy_numpy PROPERTIES LABELS integration)
endif()

# Pillow-exact resampling (test_resample_pil.py with resample_probe): every filter, up and down, odd sizes,
# 1-px images and targets, strong and mild ratios; Pillow (Debian's python3-pil) writes the goldens at
# test time. The Qwen2.5-VL processor (test_image_processor.py): `affordance preprocess` against the NumPy +
# PIL transcription of transformers' Qwen2VLImageProcessor (qwen_processor_ref.py), bit for bit.
add_executable(resample_probe resample_probe.cpp)
target_link_libraries(resample_probe PRIVATE aff_native)
target_compile_options(resample_probe PRIVATE -Wall -Wextra)
if(AFF_DEBIAN_PYTHON)
  add_test(NAME resample_pil COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_resample_pil.py $<TARGET_FILE:resample_probe>)
  set_tests_properties(resample_pil PROPERTIES LABELS golden TIMEOUT 300)
  add_test(NAME image_processor_cli
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_image_processor.py $<TARGET_FILE:affordance>)
  set_tests_properties(image_processor_cli PROPERTIES LABELS golden TIMEOUT 300)
endif()
