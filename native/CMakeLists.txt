# Host-only adapters and the `affordance` CLI. CLI11 (Debian libcli11-dev) parses the command line.
find_package(Threads REQUIRED)

add_library(aff_native STATIC
  io/files.cpp
  io/dataset_io.cpp
  io/vectors_io.cpp
  io/similarity_io.cpp
  cli/eval_cmd.cpp
  cli/mask_cmd.cpp
  cli/reward_cmd.cpp
  cli/segment_cmd.cpp
  backends/grabcut.cpp
  backends/segmenters.cpp
)
target_include_directories(aff_native PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(aff_native SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
target_link_libraries(aff_native PUBLIC aff_engine Threads::Threads)
target_compile_options(aff_native PRIVATE -Wall -Wextra)
# Layout importers (InstructPart, AGD20K, UMD) and `affordance derive` / `affordance validate`.
target_sources(aff_native PRIVATE importers/instructpart.cpp importers/agd20k.cpp importers/umd.cpp
               cli/derive_cmd.cpp cli/validate_cmd.cpp)
# Dataset writer, the coco and masks importers, `affordance import` and `affordance export`.
target_sources(aff_native PRIVATE io/dataset_writer.cpp importers/coco.cpp importers/masks.cpp
               cli/import_cmd.cpp cli/export_cmd.cpp)

# SAM / SAM 2 through ONNX Runtime (cmake/onnxruntime.cmake): the real backend when tools/setup.sh has
# installed ONNX Runtime, else a stub that says how to get it. The embedding cache and `affordance
# embed` build either way (without ONNX Runtime the command says so).
include(${CMAKE_SOURCE_DIR}/cmake/onnxruntime.cmake)
target_sources(aff_native PRIVATE io/embed_cache.cpp cli/embed_cmd.cpp)
if(AFF_HAVE_ORT)
  target_sources(aff_native PRIVATE backends/ort_sam.cpp)
  target_compile_definitions(aff_native PUBLIC AFF_HAVE_ORT=1)
  target_link_libraries(aff_native PRIVATE aff_onnxruntime)
else()
  target_sources(aff_native PRIVATE backends/ort_stub.cpp)
endif()
# GrabCut (backends/grabcut.cpp): OpenCV core + imgproc only (Debian libopencv-dev, tools/setup.sh).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
target_include_directories(aff_native SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(aff_native PRIVATE opencv_core opencv_imgproc)
# The GrabCut steps themselves: aff_grabcut (shared/grabcut), the library the browser studio links too.
target_link_libraries(aff_native PUBLIC aff_grabcut)

# Tasks (tasks/<verb>.h: what a command does, callable in-process) and the CLI's shared pieces (cli/cli.h).
target_sources(aff_native PRIVATE cli/cli.cpp tasks/eval.cpp tasks/segment.cpp tasks/validate.cpp tasks/derive.cpp)

# `affordance stats`: the dataset figures (word frequencies, instruction lengths) as SVG.
target_sources(aff_native PRIVATE cli/stats_cmd.cpp)

# The review server and the studio's native window (review/, `affordance review`), and the reasoner /
# judge HTTP client with its commands (net/: infer, judge, rewrite, engine).
add_subdirectory(review)
add_subdirectory(net)

add_executable(affordance cli/main.cpp)
target_link_libraries(affordance PRIVATE aff_review aff_net aff_native)
target_include_directories(affordance SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})

add_subdirectory(python)
