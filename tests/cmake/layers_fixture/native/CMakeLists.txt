add_library(fx_native STATIC native.c)
target_include_directories(fx_native PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fx_native PUBLIC fx_shared fx_engine)
add_library(fx::native ALIAS fx_native)
