// segmenters.h - choosing a segmentation backend from a command-line spec:
//
//   grabcut              OpenCV GrabCut, no model files (grabcut.h)
//   sam2:ENC,DEC         a SAM 2 encoder/decoder pair of ONNX files, run by ONNX Runtime (ort_sam.h)
//   sam:ENC,DEC          a SAM (v1) encoder/decoder pair of ONNX files
//
//   aff::result<aff::native::segmenter_spec> spec = aff::native::segmenter_spec_parse("sam2:e.onnx,d.onnx");
//   auto seg = aff::native::segmenter_create(*spec, {.threads = 4});
//
// ENC and DEC are paths separated by ONE comma (paths holding a comma are not supported: link them).
// Errors say what was wrong and list the valid forms; a SAM spec in a build without ONNX Runtime
// is refused with how to get it (tools/setup.sh) and the GrabCut alternative.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "aff/segmenter.h"
#include "aff/status.h"

namespace aff::native {

enum class segmenter_kind { grabcut, sam1, sam2 };

struct segmenter_spec {
    segmenter_kind kind = segmenter_kind::grabcut;
    std::string encoder, decoder;  // ONNX files (SAM kinds only)
    std::string text;              // the spec as given
};

// The valid forms, for help texts and messages.
inline constexpr const char* segmenter_spec_forms =
    "grabcut | sam2:ENCODER.onnx,DECODER.onnx | sam:ENCODER.onnx,DECODER.onnx";

// Parses a spec; checks the syntax only (segmenter_create checks the files). invalid_argument, with
// field "--segmenter", on a bad spec.
result<segmenter_spec> segmenter_spec_parse(std::string_view text);

struct segmenter_options {
    int threads = 0;        // SAM: ONNX Runtime intra-op threads (0: its default)
    bool cuda = false;      // SAM: CUDA execution provider when available
    std::string cache_dir;  // SAM: embedding cache folder ("" = none); GrabCut has nothing to cache
    int64_t max_pixels = 100'000'000;
};

// A new backend instance. Missing model files are io_error naming the file; SAM without ONNX Runtime
// is unsupported.
result<std::unique_ptr<image_segmenter>> segmenter_create(const segmenter_spec& spec,
                                                          const segmenter_options& opt = {});

// True when several instances may run side by side on different threads with a speed-up (GrabCut:
// each instance is single-threaded and small). SAM instances hold a model each and use ONNX
// Runtime's own thread pool: run one.
bool segmenter_parallel_instances(const segmenter_spec& spec);

// What the backend's last segment() call did that a user should know ("" when nothing); GrabCut
// reports its tiny-box fallback here.
std::string segmenter_last_note(const image_segmenter& seg);

}  // namespace aff::native
