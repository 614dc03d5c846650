# The studio's logic and UI (shared/studio), natively: the session against a host that answers the
# review API from the real assets/sample files, the display-size rasteriser against the engine's
# decode, and the whole Dear ImGui app in a headless context driven by key and mouse events.
# Native only: under Emscripten aff_studio is built for the page (web/), whose tests are the browser ones.
if(EMSCRIPTEN)
  return()
endif()
foreach(name session session_grabcut overlay app)
  set(target shared_${name}_test)
  add_executable(${target} test_${name}.cpp)
  target_link_libraries(${target} PRIVATE aff_studio)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_include_directories(${target} SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
  target_compile_definitions(${target} PRIVATE AFF_SAMPLE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../assets/sample")
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra)
  endif()
  add_test(NAME shared.${name} COMMAND ${target})
  set_tests_properties(shared.${name} PROPERTIES LABELS unit)
endforeach()
