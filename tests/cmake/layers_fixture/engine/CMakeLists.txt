add_library(fx_engine STATIC engine.c)
target_include_directories(fx_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(AFF_PLANT STREQUAL "engine_links_shared")
  target_link_libraries(fx_engine PRIVATE fx_shared)  # defined later: links resolve by name at generate time
endif()
