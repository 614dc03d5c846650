# The sanitizer set-up (tools/sanitizers/, cmake/sanitizers.cmake; test_sanitizers.py): in every build, the
# suppression files are checked (each rule has its reason on the comment line above it and names no code
# of ours); in a sanitizer build (the asan preset), also that a test gets the options, that a Python it
# starts carries the ASan runtime and its children do not, and that sanitizer_probe's planted heap
# overflow, leak and signed overflow each fail under exactly those options.
if(AFF_DEBIAN_PYTHON)
  set(aff_probe_args)
  if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*(address|undefined)")
    add_executable(sanitizer_probe sanitizer_probe.cpp)
    target_compile_options(sanitizer_probe PRIVATE -O1)
    set(aff_probe_args $<TARGET_FILE:sanitizer_probe>)
  endif()
  add_test(NAME sanitizers
           COMMAND ${AFF_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_sanitizers.py ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                   ${aff_probe_args})
  set_tests_properties(sanitizers PROPERTIES LABELS unit)
endif()
