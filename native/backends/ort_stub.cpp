// ort_stub.cpp - ort_sam.h in a build without ONNX Runtime (cmake/onnxruntime.cmake did not find it):
// every SAM entry point is `unsupported` and says how to get ONNX Runtime.
#include "backends/ort_sam.h"

namespace aff::native {

namespace {

error no_ort(const std::string& model) {
    error e =
        make_error(errc::unsupported,
                   "this build has no ONNX Runtime, so SAM / SAM 2 models cannot run: run tools/setup.sh "
                   "(installs ONNX Runtime from npm into build/third_party/onnxruntime-1.29), then "
                   "reconfigure and rebuild (cmake --preset native-release && cmake --build build)");
    e.file = model;
    return e;
}

}  // namespace

bool ort_available() {
    return false;
}

result<std::unique_ptr<image_segmenter>> ort_sam_create(sam_contract, const std::string& encoder_path,
                                                        const std::string&, const ort_sam_options&) {
    return no_ort(encoder_path);
}

result<std::unique_ptr<sam_encoder>> ort_sam_encoder_create(const std::string& encoder_path,
                                                            std::optional<sam_contract>,
                                                            const ort_sam_options&) {
    return no_ort(encoder_path);
}

std::string ort_sam_notes(const image_segmenter&) {
    return {};
}

}  // namespace aff::native
