# aff_review: `affordance review` (the local server of the review studio, docs/review.md), its decisions
# journal, and the studio's native window (built when the studio UI target aff_studio exists).
find_package(PkgConfig REQUIRED)
pkg_check_modules(AFF_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

add_library(aff_review STATIC review_cmd.cpp server.cpp journal.cpp export_run.cpp)
target_link_libraries(aff_review PUBLIC aff_native PRIVATE PkgConfig::AFF_HTTPLIB)
target_include_directories(aff_review SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
target_compile_options(aff_review PRIVATE -Wall -Wextra)

if(TARGET aff_studio AND NOT EMSCRIPTEN)
  target_sources(aff_review PRIVATE window.cpp native_host.cpp)
  target_compile_definitions(aff_review PRIVATE AFF_HAVE_STUDIO_WINDOW=1)
  target_link_libraries(aff_review PRIVATE aff_studio aff_imgui)
  if(AFF_HAVE_ORT)
    target_link_libraries(aff_review PRIVATE aff_onnxruntime)
  endif()
endif()
