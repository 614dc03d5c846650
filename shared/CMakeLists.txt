# The tier compiled for both hosts (native/ and web/). It may link the engine only (cmake/layers.cmake).
#
# aff_grabcut: the GrabCut steps (grabcut/grabcut_region.h) that the native backend
# (native/backends/grabcut.cpp) and the browser studio (web/studio/grabcut_crop.cpp) both run. OpenCV
# core + imgproc: Debian's natively (libopencv-dev, tools/setup.sh); under Emscripten the build of
# tools/build_opencv_wasm.sh (cmake/opencv_wasm.cmake), without which the browser has no GrabCut and
# aff_grabcut is not defined.
if(EMSCRIPTEN)
  include(${CMAKE_SOURCE_DIR}/cmake/opencv_wasm.cmake)
  set(aff_grabcut_opencv "")
  if(AFF_HAVE_OPENCV_WASM)
    set(aff_grabcut_opencv aff_opencv_wasm)
  endif()
else()
  find_package(OpenCV REQUIRED COMPONENTS core imgproc)
  set(aff_grabcut_opencv opencv_core opencv_imgproc)
endif()
if(aff_grabcut_opencv)
  add_library(aff_grabcut STATIC grabcut/grabcut_region.cpp)
  target_include_directories(aff_grabcut PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  if(NOT EMSCRIPTEN)
    target_include_directories(aff_grabcut SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
  endif()
  target_link_libraries(aff_grabcut PUBLIC aff_engine ${aff_grabcut_opencv})
  target_compile_features(aff_grabcut PUBLIC cxx_std_20)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(aff_grabcut PRIVATE -Wall -Wextra)
  endif()
endif()

if(NOT AFF_HAVE_IMGUI)
  return()
endif()
# aff_studio: the review studio's UI (Dear ImGui), compiled for the browser (web/) and the native window
# (native/review). The logic (session, overlays) needs no ImGui and is tested natively (tests/shared).
file(GLOB AFF_STUDIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/studio/*.cpp)
add_library(aff_studio STATIC ${AFF_STUDIO_SOURCES})
target_include_directories(aff_studio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(aff_studio SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
target_link_libraries(aff_studio PUBLIC aff_engine aff_imgui)
target_compile_features(aff_studio PUBLIC cxx_std_20)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(aff_studio PRIVATE -Wall -Wextra)
endif()
