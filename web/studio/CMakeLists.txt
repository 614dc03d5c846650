# The browser studio bundle, written to ${CMAKE_BINARY_DIR}/studio (build/wasm/studio in the wasm preset),
# which `affordance review` serves: index.html, bridge.js, sam_contract.json, studio.js, studio.wasm and
# ort/ (ONNX Runtime Web's single-threaded SIMD runtime, copied from the npm package tools/setup.sh installs).
set(AFF_STUDIO_OUT ${CMAKE_BINARY_DIR}/studio)
set(AFF_ORT_WEB_DIST ${CMAKE_SOURCE_DIR}/build/third_party/node/node_modules/onnxruntime-web/dist
    CACHE PATH "onnxruntime-web's dist folder (the studio's ort/ is copied from it)")
set(aff_ort_files ort.wasm.min.js ort-wasm-simd-threaded.mjs ort-wasm-simd-threaded.wasm)
foreach(f IN LISTS aff_ort_files)
  if(NOT EXISTS ${AFF_ORT_WEB_DIST}/${f})
    message(FATAL_ERROR "web/studio: ${AFF_ORT_WEB_DIST}/${f} is missing (onnxruntime-web): run tools/setup.sh")
  endif()
endforeach()

if(NOT TARGET aff_studio)
  message(STATUS "web/studio: aff_studio (shared/studio) is not built: the browser studio is not built")
  return()
endif()

add_executable(affordance_studio main.cpp web_host.cpp)
target_include_directories(affordance_studio PRIVATE ${CMAKE_SOURCE_DIR}/shared ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(affordance_studio SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
target_link_libraries(affordance_studio PRIVATE aff_studio aff_imgui aff_engine)
# GrabCut (the SAM tool without a SAM model): aff_grabcut (shared/grabcut), the library the native backend
# runs too; defined under Emscripten when tools/build_opencv_wasm.sh built OpenCV core + imgproc for wasm
# (cmake/opencv_wasm.cmake, which gives the AFF_HAVE_OPENCV_WASM definition web_host.cpp tests).
if(TARGET aff_grabcut)
  target_sources(affordance_studio PRIVATE grabcut_crop.cpp)
  target_link_libraries(affordance_studio PRIVATE aff_grabcut)
endif()
set_target_properties(affordance_studio PROPERTIES OUTPUT_NAME studio SUFFIX ".js"
                      RUNTIME_OUTPUT_DIRECTORY ${AFF_STUDIO_OUT}
                      LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/library_web_host.js)
set(AFF_STUDIO_OPT -O2 CACHE STRING "The studio's link optimisation (-O2: see the size / load figures in bench/README.md)")
target_compile_options(affordance_studio PRIVATE ${AFF_STUDIO_OPT})
target_link_options(affordance_studio PRIVATE
  ${AFF_STUDIO_OPT}
  --js-library ${CMAKE_CURRENT_SOURCE_DIR}/library_web_host.js
  -sALLOW_MEMORY_GROWTH=1
  -sINITIAL_MEMORY=33554432
  -sENVIRONMENT=web
  -sEXPORTED_FUNCTIONS=_main,_malloc,_free
  -sWASM_ASYNC_COMPILATION=1
)

# The page, the bridge and ONNX Runtime Web beside the wasm; re-copied when they change.
set(aff_bundle_outputs)
foreach(f index.html bridge.js)
  add_custom_command(OUTPUT ${AFF_STUDIO_OUT}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${AFF_STUDIO_OUT}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f} VERBATIM)
  list(APPEND aff_bundle_outputs ${AFF_STUDIO_OUT}/${f})
endforeach()
foreach(f IN LISTS aff_ort_files)
  add_custom_command(OUTPUT ${AFF_STUDIO_OUT}/ort/${f}
                     COMMAND ${CMAKE_COMMAND} -E make_directory ${AFF_STUDIO_OUT}/ort
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${AFF_ORT_WEB_DIST}/${f} ${AFF_STUDIO_OUT}/ort/${f}
                     DEPENDS ${AFF_ORT_WEB_DIST}/${f} VERBATIM)
  list(APPEND aff_bundle_outputs ${AFF_STUDIO_OUT}/ort/${f})
endforeach()
# sam_contract.json: the engine's SAM / SAM 2 I/O contract (aff/sam_contract.h) for bridge.js, written by
# a tiny tool built from the engine (run under node through CMAKE_CROSSCOMPILING_EMULATOR).
add_executable(write_sam_contract write_sam_contract.cpp)
target_link_libraries(write_sam_contract PRIVATE aff_engine)
if(EMSCRIPTEN)
  target_link_options(write_sam_contract PRIVATE -sNODERAWFS=1 -sSINGLE_FILE=1 -sWASM_ASYNC_COMPILATION=0
                      -sEXIT_RUNTIME=1)
  set_target_properties(write_sam_contract PROPERTIES SUFFIX ".js")
endif()
add_custom_command(OUTPUT ${AFF_STUDIO_OUT}/sam_contract.json
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${AFF_STUDIO_OUT}
                   COMMAND write_sam_contract ${AFF_STUDIO_OUT}/sam_contract.json
                   DEPENDS write_sam_contract VERBATIM)
list(APPEND aff_bundle_outputs ${AFF_STUDIO_OUT}/sam_contract.json)
add_custom_target(affordance_studio_bundle ALL DEPENDS ${aff_bundle_outputs})
add_dependencies(affordance_studio affordance_studio_bundle)
