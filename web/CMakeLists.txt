# web/: the browser side: the engine's evaluation core as a wasm module for the page and for node
# (web/engine_api.cpp, embind), and the review studio's browser host (web/studio, below).
add_executable(affordance_engine engine_api.cpp)
target_link_libraries(affordance_engine PRIVATE aff_engine)
target_include_directories(affordance_engine SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
set_target_properties(affordance_engine PROPERTIES SUFFIX ".js")
target_link_options(affordance_engine PRIVATE
  --bind
  -sMODULARIZE=1
  -sEXPORT_NAME=createAffordanceEngine
  -sALLOW_MEMORY_GROWTH=1
  -sSINGLE_FILE=1
  -sWASM_ASYNC_COMPILATION=1
  -sENVIRONMENT=web,node
)

# The review studio in the browser (web/studio): Dear ImGui + WebGL2, bundled into ${CMAKE_BINARY_DIR}/studio.
if(AFF_HAVE_IMGUI)
  add_subdirectory(studio)
else()
  message(STATUS "web/studio: Dear ImGui sources missing (run tools/setup.sh): the browser studio is not built")
endif()
