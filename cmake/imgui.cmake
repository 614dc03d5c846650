# imgui.cmake - Dear ImGui 1.86 (core + GLFW and OpenGL 3 backends) from the sources tools/setup.sh
# fetches with `apt-get source imgui` into build/third_party/imgui-1.86 (never committed; ref:
# docs/reference/toolchain.md "Dear ImGui"). Natively it links Debian's GLFW 3 and OpenGL; under
# Emscripten its built-in JS GLFW and WebGL2 (the backend then emits `#version 300 es`).
#
# Defines, when the sources are there:
#   aff_imgui        a static library (PUBLIC include dirs: the sources and their backends/)
#   AFF_HAVE_IMGUI   ON, else OFF (the studio and its tests are then not built)
set(AFF_IMGUI_DIR "${CMAKE_SOURCE_DIR}/build/third_party/imgui-1.86" CACHE PATH "Dear ImGui 1.86 sources")
set(AFF_HAVE_IMGUI OFF)
if(EXISTS "${AFF_IMGUI_DIR}/imgui.cpp" AND EXISTS "${AFF_IMGUI_DIR}/backends/imgui_impl_opengl3.cpp")
  if(NOT EMSCRIPTEN)
    find_package(PkgConfig QUIET)
    if(PkgConfig_FOUND)
      pkg_check_modules(AFF_GLFW QUIET IMPORTED_TARGET glfw3)
    endif()
    find_package(OpenGL QUIET)
  endif()
  if(EMSCRIPTEN OR (AFF_GLFW_FOUND AND OPENGL_FOUND))
    set(AFF_HAVE_IMGUI ON)
    if(NOT TARGET aff_imgui)
      add_library(aff_imgui STATIC
        ${AFF_IMGUI_DIR}/imgui.cpp ${AFF_IMGUI_DIR}/imgui_draw.cpp ${AFF_IMGUI_DIR}/imgui_tables.cpp
        ${AFF_IMGUI_DIR}/imgui_widgets.cpp ${AFF_IMGUI_DIR}/imgui_demo.cpp
        ${AFF_IMGUI_DIR}/backends/imgui_impl_glfw.cpp ${AFF_IMGUI_DIR}/backends/imgui_impl_opengl3.cpp)
      target_include_directories(aff_imgui SYSTEM PUBLIC ${AFF_IMGUI_DIR} ${AFF_IMGUI_DIR}/backends)
      if(EMSCRIPTEN)
        target_compile_options(aff_imgui PUBLIC -sUSE_GLFW=3)
        target_link_options(aff_imgui PUBLIC -sUSE_GLFW=3 -sUSE_WEBGL2=1 -sFULL_ES3=1
                            -sMIN_WEBGL_VERSION=2 -sMAX_WEBGL_VERSION=2)
      else()
        target_link_libraries(aff_imgui PUBLIC PkgConfig::AFF_GLFW OpenGL::GL ${CMAKE_DL_LIBS})
      endif()
    endif()
    message(STATUS "Dear ImGui: ${AFF_IMGUI_DIR} (the review studio is built)")
  else()
    message(STATUS "Dear ImGui: GLFW 3 or OpenGL missing (run tools/setup.sh): the native studio window is not built")
  endif()
else()
  message(STATUS "Dear ImGui: no sources in ${AFF_IMGUI_DIR} (run tools/setup.sh): the review studio is not built")
endif()
