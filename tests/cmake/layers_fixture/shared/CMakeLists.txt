add_library(fx_shared STATIC shared.c)
target_link_libraries(fx_shared PUBLIC fx_engine)
# An INTERFACE target in shared/ (as cmake/opencv_wasm.cmake's aff_opencv_wasm is).
add_library(fx_shared_iface INTERFACE)
target_include_directories(fx_shared_iface INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
if(AFF_PLANT STREQUAL "shared_iface_links_native")
  target_link_libraries(fx_shared_iface INTERFACE fx_native)
endif()
