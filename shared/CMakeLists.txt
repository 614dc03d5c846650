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
