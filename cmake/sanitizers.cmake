# Sanitizer runs (the asan preset; CONTRIBUTING.md "Sanitizers"). Included by tests/CMakeLists.txt.
#
# When the build compiles with -fsanitize=address and/or undefined, every test CTest runs, whatever folder
# registered it and whatever it starts (Python, our CLI, a server), gets the runtime options below: the
# tests folder's TEST_INCLUDE_FILES names build/<dir>/sanitizer_env.cmake, which ctest runs before any test
# of that folder; it sets the variables in ctest's own environment, which each test inherits. So a new
# suite needs nothing of its own. Options already in the caller's environment come after ours and win
# (e.g. ASAN_OPTIONS=detect_leaks=0 ctest ... to look at something else first).
#
#   ASAN_OPTIONS   halt_on_error=1 (the first error ends the process with exit code 1, which fails the
#                  test), detect_leaks=1 (LeakSanitizer at exit), strict_init_order=1 +
#                  check_initialization_order=1 (static-initialisation order bugs across files),
#                  detect_stack_use_after_return=1.
#   LSAN_OPTIONS   suppressions=tools/sanitizers/lsan.supp (third-party frames only, each with its reason),
#                  print_suppressions=0 (no table of what was suppressed after every process).
#   UBSAN_OPTIONS  suppressions=tools/sanitizers/ubsan.supp, halt_on_error=1 (a report fails the test;
#                  the code is built recoverable, so without this UBSan only prints), print_stacktrace=1.
#   PYTHONPATH     tools/sanitizers/python first: its sitecustomize.py re-executes Debian's python3 (not
#                  instrumented) with the ASan runtime (AFF_ASAN_RUNTIME, gcc's libasan.so) in LD_PRELOAD,
#                  which importing our instrumented Python module needs, and keeps LD_PRELOAD from the
#                  processes python starts.
# ref: the sanitizer flags are those of gcc 12's libsanitizer (docs/reference/sanitizers.md).
set(aff_sanitize_address OFF)
set(aff_sanitize_undefined OFF)
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
  set(aff_sanitize_address ON)
endif()
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined")
  set(aff_sanitize_undefined ON)
endif()

if(aff_sanitize_address OR aff_sanitize_undefined)
  set(aff_san_dir ${CMAKE_SOURCE_DIR}/tools/sanitizers)
  set(aff_asan_runtime "")
  if(aff_sanitize_address)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE aff_asan_runtime
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${aff_asan_runtime}" OR NOT EXISTS "${aff_asan_runtime}")
      message(FATAL_ERROR "${CMAKE_CXX_COMPILER} -print-file-name=libasan.so gave '${aff_asan_runtime}', not a "
                          "file: the Python suites of a sanitizer build need the ASan runtime (Debian: libasan8)")
    endif()
  endif()
  set(aff_san_env ${CMAKE_CURRENT_BINARY_DIR}/sanitizer_env.cmake)
  # The script runs inside ctest; \$ENV{...} is read there, when the tests run.
  file(WRITE ${aff_san_env}
"# Written by cmake/sanitizers.cmake: the sanitizer runtime options every test of this build inherits.
set(ENV{ASAN_OPTIONS} \"halt_on_error=1:detect_leaks=1:strict_init_order=1:check_initialization_order=1:detect_stack_use_after_return=1:\$ENV{ASAN_OPTIONS}\")
set(ENV{LSAN_OPTIONS} \"suppressions=${aff_san_dir}/lsan.supp:print_suppressions=0:\$ENV{LSAN_OPTIONS}\")
set(ENV{UBSAN_OPTIONS} \"suppressions=${aff_san_dir}/ubsan.supp:halt_on_error=1:print_stacktrace=1:\$ENV{UBSAN_OPTIONS}\")
set(ENV{AFF_ASAN_RUNTIME} \"${aff_asan_runtime}\")
if(DEFINED ENV{PYTHONPATH} AND NOT \"\$ENV{PYTHONPATH}\" STREQUAL \"\")
  set(ENV{PYTHONPATH} \"${aff_san_dir}/python:\$ENV{PYTHONPATH}\")
else()
  set(ENV{PYTHONPATH} \"${aff_san_dir}/python\")
endif()
")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${aff_san_env})
  message(STATUS "Sanitizer build: tests run with tools/sanitizers/ options and suppressions (${aff_san_env})")
endif()
