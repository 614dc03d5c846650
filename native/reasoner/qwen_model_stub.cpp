// qwen_model_stub.cpp - the reasoner when the build has no libtorch: every call says how to enable it.
#include "reasoner/qwen_model.h"

namespace aff::reasoner {

struct qwen_model::impl {};

bool torch_built() { return false; }
std::string torch_version() { return ""; }
std::string torch_missing_message() {
    return "this affordance was built without libtorch, so the local reasoner is off. Install it (Debian: "
           "apt-get install libtorch-dev, or tools/setup.sh; GPU hosts: a PyTorch with CUDA) and reconfigure with "
           "-DAFF_TORCH=on (GPU: -DCMAKE_PREFIX_PATH=$(python3 -c 'import torch;print(torch.utils.cmake_prefix_path)')); "
           "see docs/reasoner.md";
}

qwen_model::qwen_model(std::unique_ptr<impl> p) : p_(std::move(p)) {}
qwen_model::~qwen_model() = default;
result<std::unique_ptr<qwen_model>> qwen_model::load(const std::string&, const run_options&) {
    return make_error(errc::unsupported, torch_missing_message());
}
const qwen_config& qwen_model::config() const {
    static qwen_config c;
    return c;
}
const load_report& qwen_model::report() const {
    static load_report r;
    return r;
}
const std::vector<int64_t>& qwen_model::stop_ids() const {
    static std::vector<int64_t> s;
    return s;
}
std::string qwen_model::device_name() const { return ""; }
result<std::vector<float>> qwen_model::forward_logits(const prompt_input&) {
    return make_error(errc::unsupported, torch_missing_message());
}
result<std::vector<generation>> qwen_model::generate(const std::vector<prompt_input>&, const sample_options&) {
    return make_error(errc::unsupported, torch_missing_message());
}

}  // namespace aff::reasoner
