// ort_sam.h - SAM and SAM 2 encoder/decoder pairs run by ONNX Runtime (C++ API), as an
// image_segmenter (engine/include/aff/segmenter.h).
//
// Contracts (docs/reference/sam-onnx.md): SAM encoder as samexporter exports it (`input_image`
// HxWx3 float 0..255, long side 1024 -> `image_embeddings`) with the official SAM decoder export (with
// or without --return-single-mask); SAM 2 encoder as samexporter exports it (`image` [1,3,1024,1024]
// -> `high_res_feats_0`, `high_res_feats_1`, `image_embed`) with its decoder (low-res masks + scores).
// Input and output names and shapes are read at load time; a model that does not fit says what was
// expected and what it has.
//
//   auto seg = aff::native::ort_sam_create(aff::sam_contract::sam2, "enc.onnx", "dec.onnx", {.threads = 4});
//   if (!seg) { report(seg.error()); }
//   (*seg)->set_image(rgb, w, h, "images/mug.png");   // the encoder (or the embedding cache)
//   aff::result<aff::seg_result> r = (*seg)->segment(req);   // the decoder, once per prompt
//
// With `cache_dir`, set_image looks the image up in the embedding cache (io/embed_cache.h; the key is
// the pixels' hash, so any non-empty `key` enables it: "" means no caching) and writes what it
// computes. `affordance embed` fills the same cache offline. Errors are results, never exceptions
// (ONNX Runtime's are caught and reported with the model file).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "aff/sam.h"
#include "aff/segmenter.h"
#include "aff/status.h"
#include "io/embed_cache.h"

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

// The encoder alone, for computing embeddings offline (`affordance embed`).
class sam_encoder {
public:
    virtual ~sam_encoder() = default;
    virtual sam_contract contract() const = 0;
    // embed_model_hash of the encoder file (computed at creation).
    virtual const std::string& model_hash() const = 0;
    // The embedding of an 8-bit RGB image (row-major, 3 bytes a pixel); invalid_argument above
    // max_pixels or for an empty image.
    virtual result<sam_embedding> encode(const uint8_t* rgb, int width, int height) = 0;
    // Whether a stored embedding fits this encoder and image: contract, model hash, image size, and the
    // tensors' names and shapes. The error says what differs.
    virtual status check(const sam_embedding& e, extent image) const = 0;
};

// `contract` nullopt: taken from the encoder's input name (`image` -> sam2, `input_image` -> sam).
result<std::unique_ptr<sam_encoder>> ort_sam_encoder_create(const std::string& encoder_path,
                                                            std::optional<sam_contract> contract,
                                                            const ort_sam_options& opt);

// What a backend made of its options that a user should know ("" when nothing): e.g. that CUDA was asked
// for but this ONNX Runtime has no CUDA provider, or that a cache file was corrupt and recomputed.
// Also printed to stderr once, as "note: ...". For image_segmenters not made by ort_sam_create: "".
std::string ort_sam_notes(const image_segmenter& seg);

}  // namespace aff::native
