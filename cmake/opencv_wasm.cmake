# opencv_wasm.cmake - OpenCV core + imgproc built for WebAssembly by tools/build_opencv_wasm.sh (from
# Debian's sources) into build/third_party/opencv-wasm-<debian version>/. Defines, when found (and only
# in an Emscripten build):
#   aff_opencv_wasm        INTERFACE target: the headers, libopencv_imgproc.a, libopencv_core.a, libz.a
#   AFF_HAVE_OPENCV_WASM   ON, and the compile definition AFF_HAVE_OPENCV_WASM=1 on the target
# AFF_OPENCV_WASM_DIR overrides the prefix; -DAFF_OPENCV_WASM=OFF turns it off (the studio's SAM tool then
# has no GrabCut fallback in the browser).
include_guard(GLOBAL)
option(AFF_OPENCV_WASM "Link OpenCV for wasm (GrabCut) into the browser studio when tools/build_opencv_wasm.sh built it" ON)
set(AFF_HAVE_OPENCV_WASM OFF)
if(NOT EMSCRIPTEN OR NOT AFF_OPENCV_WASM)
  return()
endif()
if(NOT AFF_OPENCV_WASM_DIR)
  file(GLOB aff_cvw_candidates LIST_DIRECTORIES true ${CMAKE_SOURCE_DIR}/build/third_party/opencv-wasm-*)
  set(aff_cvw_found "")
  foreach(d IN LISTS aff_cvw_candidates)
    if(EXISTS ${d}/.stamp AND EXISTS ${d}/lib/libopencv_core.a AND EXISTS ${d}/lib/libopencv_imgproc.a)
      set(aff_cvw_found ${d})
    endif()
  endforeach()
  set(AFF_OPENCV_WASM_DIR "${aff_cvw_found}")
endif()
if(NOT AFF_OPENCV_WASM_DIR OR NOT EXISTS ${AFF_OPENCV_WASM_DIR}/lib/libopencv_core.a)
  message(STATUS "OpenCV for wasm: not built (run tools/build_opencv_wasm.sh): the browser studio has no GrabCut")
  return()
endif()
add_library(aff_opencv_wasm INTERFACE)
target_include_directories(aff_opencv_wasm SYSTEM INTERFACE ${AFF_OPENCV_WASM_DIR}/include)
# imgproc before core before zlib: static link order.
target_link_libraries(aff_opencv_wasm INTERFACE ${AFF_OPENCV_WASM_DIR}/lib/libopencv_imgproc.a
                      ${AFF_OPENCV_WASM_DIR}/lib/libopencv_core.a ${AFF_OPENCV_WASM_DIR}/lib/libz.a)
target_compile_definitions(aff_opencv_wasm INTERFACE AFF_HAVE_OPENCV_WASM=1)
set(AFF_HAVE_OPENCV_WASM ON)
message(STATUS "OpenCV for wasm: ${AFF_OPENCV_WASM_DIR} (GrabCut in the browser studio)")
