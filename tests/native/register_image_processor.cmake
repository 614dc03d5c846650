# native/io/npy.h against numpy (test_npy.py with npy_probe): float32 / int64 files numpy.load reads
# bit-exactly, numpy-written files read back, errors naming the file.
add_executable(npy_probe npy_probe.cpp)
target_link_libraries(npy_probe PRIVATE aff_native)
target_compile_options(npy_probe PRIVATE -Wall -Wextra)
if(AFF_DEBIAN_PYTHON)
  add_test(NAME npy_numpy COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_npy.py $<TARGET_FILE:npy_probe>)
  set_tests_properties(npy_numpy PROPERTIES LABELS integration)
endif()
