// ort_sam.h - SAM and SAM 2 encoder/decoder pairs run by ONNX Runtime (C++ API), as an
// image_segmenter (engine/include/aff/segmenter.h).
//
// Contracts (../shared/reference/sam-onnx.md): SAM encoder as samexporter exports it (`input_image`
// HxWx3 float 0..255, long side 1024 -> `image_embeddings`) with the official SAM decoder export (with
// or without --return-single-mask); SAM 2 encoder as samexporter exports it (`image` [1,3,1024,1024]
// -> `high_res_feats_0`, `high_res_feats_1`, `image_embed`) with its decoder (low-res masks + scores).
// Input and output names and shapes are read at load time; a model that does not fit says what was
// expected and what it has.
#pragma once

#include <memory>
#include <string>

#include "aff/sam.h"
#include "aff/segmenter.h"
#include "aff/status.h"

namespace aff::native {

struct ort_sam_options {
    int threads = 0;             // intra-op threads; 0: ONNX Runtime's default
    bool cuda = false;           // use the CUDA execution provider when the library has it
    std::string cache_dir;       // embedding cache folder ("" = none), see embed_cache.h
    int64_t max_pixels = 100'000'000;  // larger images are refused (reported and skipped by callers)
};

// True when this build has ONNX Runtime (tools/setup.sh installs it from npm into build/third_party).
bool ort_available();

result<std::unique_ptr<image_segmenter>> ort_sam_create(sam_contract contract, const std::string& encoder_path,
                                                        const std::string& decoder_path, const ort_sam_options& opt);

}  // namespace aff::native
