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

# The local reasoner (Qwen2.5-VL on libtorch, cmake/torch.cmake): only reasoner/qwen_model.cpp includes
# torch; without libtorch a stub says how to enable it. `affordance model ...` (tasks/model.cpp).
include(${CMAKE_SOURCE_DIR}/cmake/torch.cmake)
if(AFF_HAVE_TORCH)
  add_library(aff_reasoner STATIC reasoner/qwen_model.cpp)
  target_include_directories(aff_reasoner SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
  separate_arguments(aff_torch_flags UNIX_COMMAND "${TORCH_CXX_FLAGS}")
  target_compile_options(aff_reasoner PRIVATE ${aff_torch_flags} -Wall -Wextra -Wno-unused-parameter)
  target_link_libraries(aff_reasoner PRIVATE ${TORCH_LIBRARIES})
  target_compile_definitions(aff_reasoner PUBLIC AFF_HAVE_TORCH=1)
else()
  add_library(aff_reasoner STATIC reasoner/qwen_model_stub.cpp)
endif()
target_include_directories(aff_reasoner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(aff_reasoner PUBLIC aff_engine)
target_sources(aff_native PRIVATE tasks/model.cpp cli/model_cmd.cpp)
target_link_libraries(aff_native PUBLIC aff_reasoner)

add_executable(affordance cli/main.cpp)
target_link_libraries(affordance PRIVATE aff_review aff_net aff_native)
target_include_directories(affordance SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})

add_subdirectory(python)

# .npy files (io/npy.cpp) and `affordance preprocess` (the Qwen2.5-VL image processor, tasks/preprocess.cpp).
target_sources(aff_native PRIVATE io/npy.cpp tasks/preprocess.cpp cli/preprocess_cmd.cpp)
# `affordance tokenize` (cli/tokenize_cmd.cpp) over tasks/tokenize (loaders other commands reuse).
target_sources(aff_native PRIVATE tasks/tokenize.cpp cli/tokenize_cmd.cpp)
