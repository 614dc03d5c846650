# onnxruntime.cmake - finds the project-local ONNX Runtime that tools/setup.sh installs from npm
# (build/third_party/onnxruntime-1.29/{include,lib}; ref: docs/reference/toolchain.md "ONNX
# Runtime, native"). ONNX Runtime is not in Debian and is never committed.
#
# Defines, when found:
#   aff_onnxruntime      an IMPORTED GLOBAL shared library target (headers as SYSTEM includes; CMake
#                        puts its folder in the build RPATH, so nothing needs LD_LIBRARY_PATH)
#   AFF_HAVE_ORT         ON (also in the cache, for tests/ and bench/), else OFF
#   AFF_ORT_PREFIX       the prefix used
# -DAFF_ORT_PREFIX=... points at another install; -DAFF_WITH_ORT=OFF builds the stub even when found.
option(AFF_WITH_ORT "Build the ONNX Runtime SAM backend when ONNX Runtime is installed" ON)
set(AFF_ORT_PREFIX "${CMAKE_SOURCE_DIR}/build/third_party/onnxruntime-1.29" CACHE PATH
    "ONNX Runtime prefix (include/onnxruntime_cxx_api.h, lib/libonnxruntime.so)")

set(AFF_HAVE_ORT OFF)
if(AFF_WITH_ORT AND EXISTS "${AFF_ORT_PREFIX}/include/onnxruntime_cxx_api.h"
   AND EXISTS "${AFF_ORT_PREFIX}/lib/libonnxruntime.so")
  set(AFF_HAVE_ORT ON)
  if(NOT TARGET aff_onnxruntime)
    add_library(aff_onnxruntime SHARED IMPORTED GLOBAL)
    set_target_properties(aff_onnxruntime PROPERTIES
      IMPORTED_LOCATION "${AFF_ORT_PREFIX}/lib/libonnxruntime.so"
      IMPORTED_SONAME "libonnxruntime.so.1"
      INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${AFF_ORT_PREFIX}/include"
      INTERFACE_INCLUDE_DIRECTORIES "${AFF_ORT_PREFIX}/include")
  endif()
  message(STATUS "ONNX Runtime: ${AFF_ORT_PREFIX} (SAM / SAM 2 backend and its tests enabled)")
elseif(NOT AFF_WITH_ORT)
  message(STATUS "ONNX Runtime: disabled (AFF_WITH_ORT=OFF): SAM backends are stubs, their tests are not registered")
else()
  message(STATUS "ONNX Runtime: not found in ${AFF_ORT_PREFIX}: run tools/setup.sh to install it; until then "
                 "the SAM backends are stubs and their tests and benchmark are not registered")
endif()
set(AFF_HAVE_ORT ${AFF_HAVE_ORT} CACHE INTERNAL "ONNX Runtime found (set by cmake/onnxruntime.cmake)" FORCE)
