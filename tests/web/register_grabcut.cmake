# The browser studio's GrabCut (web/studio/grabcut_crop.cpp) compiled natively against Debian's OpenCV
# and compared with the native backend (native/backends/grabcut.cpp) on the sample images.
if(NOT EMSCRIPTEN AND TARGET aff_native)
  find_package(OpenCV QUIET COMPONENTS core imgproc)
  if(OpenCV_FOUND)
    add_executable(test_grabcut_crop ${CMAKE_CURRENT_LIST_DIR}/test_grabcut_crop.cpp
                   ${CMAKE_SOURCE_DIR}/web/studio/grabcut_crop.cpp)
    target_include_directories(test_grabcut_crop PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/shared
                               ${CMAKE_SOURCE_DIR}/web/studio ${CMAKE_SOURCE_DIR}/native)
    target_include_directories(test_grabcut_crop SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${AFF_THIRD_PARTY_INCLUDE})
    target_link_libraries(test_grabcut_crop PRIVATE aff_native aff_engine opencv_core opencv_imgproc)
    target_compile_definitions(test_grabcut_crop PRIVATE AFF_SAMPLE_DIR="${CMAKE_SOURCE_DIR}/assets/sample")
    target_compile_options(test_grabcut_crop PRIVATE -Wall -Wextra)
    add_test(NAME web.grabcut_crop COMMAND test_grabcut_crop)
    set_tests_properties(web.grabcut_crop PROPERTIES LABELS unit)
  endif()
endif()

# The native window's GrabCut (native/review/native_host.cpp) against a real in-process review server.
if(NOT EMSCRIPTEN AND TARGET aff_review AND TARGET aff_studio)
  add_executable(test_native_host_grabcut ${CMAKE_SOURCE_DIR}/tests/native/test_native_host_grabcut.cpp)
  target_include_directories(test_native_host_grabcut PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/shared
                             ${CMAKE_SOURCE_DIR}/native)
  target_include_directories(test_native_host_grabcut SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
  target_link_libraries(test_native_host_grabcut PRIVATE aff_review aff_native aff_engine)
  target_compile_definitions(test_native_host_grabcut PRIVATE AFF_SAMPLE_DIR="${CMAKE_SOURCE_DIR}/assets/sample"
                             AFF_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/native_host_grabcut_tmp")
  target_compile_options(test_native_host_grabcut PRIVATE -Wall -Wextra)
  add_test(NAME native_host.grabcut COMMAND test_native_host_grabcut)
  set_tests_properties(native_host.grabcut PROPERTIES LABELS integration)
endif()
