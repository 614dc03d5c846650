// model.h - `affordance model info | forward | generate` as library functions: options in, a report out,
// no printing (native/cli/model_cmd.cpp prints). docs/reasoner.md "## Commands".
//
//   aff::tasks::model_info_options o;  o.model = "ckpt/";
//   aff::result<aff::tasks::model_info_report> r = aff::tasks::model_info(o);   // no libtorch needed
//
// forward / generate build one user turn as Qwen2.5-VL's chat template writes it (system "You are a
// helpful assistant.", then the image, then the text, then the generation prompt), run the checkpoint's
// own tokenizer.json and preprocessor_config.json (the image at its own size: no 840 squash), and run the
// model (native/reasoner/qwen_model.h). Test-only inputs bypass the tokenizer / processor: `ids_in`
// (a JSON file {"ids": [...]}; for generate also a list of id lists = one batch, each row with the image) and `pixels_in` (.npy float32 [patches, C*T*P*P]) with `grid_thw`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "aff/qwen_config.h"
#include "aff/status.h"
#include "aff/tokenizer.h"
#include "reasoner/qwen_model.h"

namespace aff::tasks {

struct model_info_options {
    std::string model;  // checkpoint folder
};

struct model_info_report {
    std::string dir;
    qwen_config config;
    qwen_generation_config generation;
    bool has_generation_config = false;
    std::vector<std::string> shards;
    std::string disk_dtypes;     // "BF16", "F32", "F32+BF16"
    int64_t tensors = 0;
    int64_t parameters = 0;      // elements in the files (what loads)
    int64_t bytes = 0;           // tensor bytes in the files
    int64_t parameters_config = 0;  // what config.json implies
    std::string key_layout;      // "hub" (model.* / visual.*) or "transformers>=4.52" (model.language_model.*)
    bool torch = false;          // this build can run it
    std::string torch_version;
};

result<model_info_report> model_info(const model_info_options& o);
std::string model_info_json(const model_info_report& r);  // one JSON object, pretty-printed
std::string model_info_text(const model_info_report& r);

struct model_input_options {
    std::string model, image, prompt;
    std::string ids_in;       // test-only: ids from {"ids": [...]} instead of the tokenizer
    std::string pixels_in;    // test-only: pixel values .npy instead of the image processor
    std::vector<int64_t> grid_thw;  // with pixels_in
    std::string device = "cpu", dtype = "fp32";
    int threads = 0;
};

struct model_forward_options : model_input_options {
    std::string out;      // logits .npy, float32 [seq, vocab]
    std::string ids_out;  // {"ids": [...]} of the input
};

struct model_forward_report {
    std::vector<int64_t> ids;
    int64_t vocab = 0;
    std::vector<int64_t> grid_thw;  // of the image (empty: text only)
    double load_s = 0, run_s = 0;
};

result<model_forward_report> model_forward(const model_forward_options& o);

struct model_generate_options : model_input_options {
    reasoner::sample_options sample;
    int batch_copies = 1;  // test-only: the same prompt this many times in one batch
};

struct model_generate_report {
    std::vector<int64_t> prompt_ids;
    std::vector<reasoner::generation> outputs;  // one per batch row
    std::vector<std::string> texts;             // decoded new tokens (special tokens skipped)
    double load_s = 0, run_s = 0;
};

result<model_generate_report> model_generate(const model_generate_options& o);

// The prompt of one user turn, tokenized, with the image processed (shared by forward, generate and
// infer --model).
struct prompt_build {
    reasoner::prompt_input input;
    std::vector<std::vector<int64_t>> batch_ids;  // test: --ids holding a list of lists (one batch, left padded)
    std::vector<int64_t> grid_thw;
};
result<prompt_build> model_build_prompt(const model_input_options& o, const qwen_config& cfg);

// The checkpoint's tokenizer.json.
result<tokenizer> model_load_tokenizer(const std::string& model_dir);

}  // namespace aff::tasks
