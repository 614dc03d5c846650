# aff_engine: the portable core. Standard library + header-only nlohmann-json and stb only; builds
# with g++ 12 and em++ 3.1.6. No exceptions cross its API.
add_library(aff_engine STATIC
  src/status.cpp
  src/geometry.cpp
  src/mask.cpp
  src/rle.cpp
  src/metrics.cpp
  src/heatmap.cpp
  src/image.cpp
  src/json_util.cpp
  src/dataset.cpp
  src/eval.cpp
  src/json_lite.cpp
  src/response.cpp
  src/grpo.cpp
  src/reward.cpp
  src/assignment.cpp
  src/stb_impl.cpp
  src/word_vectors.cpp
  src/wordnet.cpp
  src/matfile.cpp
  src/sam.cpp
  src/segmenter.cpp
  src/polygon.cpp
  src/review.cpp
  src/prompt.cpp
  src/chat.cpp
  src/judge.cpp
  src/overlay.cpp
)
# polygon.cpp reproduces pycocotools' rounding step by step: no fused multiply-add.
set_source_files_properties(src/polygon.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_include_directories(aff_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(aff_engine SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
target_compile_features(aff_engine PUBLIC cxx_std_20)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(aff_engine PRIVATE -Wall -Wextra -Wpedantic)
endif()
if(EMSCRIPTEN)
  target_compile_options(aff_engine PUBLIC -msimd128)
endif()
# The SAM / SAM 2 encoder and decoder I/O contract (aff/sam_contract.h), read by every host.
target_sources(aff_engine PRIVATE src/sam_contract.cpp)
# The reasoner's portable parts: safetensors headers / shard index, Qwen2.5-VL config.json.
target_sources(aff_engine PRIVATE src/safetensors.cpp src/qwen_config.cpp)
# The Qwen2 byte-level BPE tokenizer (tokenizer.h) over generated Unicode tables
# (tools/gen_unicode_tables.py), and the Qwen2.5-VL chat template (qwen_chat.h).
target_sources(aff_engine PRIVATE src/tokenizer.cpp src/unicode.cpp src/unicode_tables.cpp src/qwen_chat.cpp)
# The Qwen2.5-VL image processor and Pillow's resampling (pixel-exact: no fused multiply-add).
target_sources(aff_engine PRIVATE src/resample.cpp src/image_processor.cpp)
set_source_files_properties(src/resample.cpp src/image_processor.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
