// `affordance model info | forward | generate`: the local Qwen2.5-VL reasoner (docs/reasoner.md).
//
//   affordance model info --model DIR [--json]
//   affordance model forward --model DIR [--image IMG] --prompt TEXT --out FILE.npy [--ids-out FILE.json]
//                            [--device cpu|cuda[:N]] [--dtype fp32|bf16|fp16]
//   affordance model generate --model DIR [--image IMG] --prompt TEXT [--max-new-tokens N] [--temperature T]
//                             [--top-p P] [--top-k K] [--seed S] [--json]
// The thin printing layer over native/tasks/model.h.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.h"
#include "tasks/model.h"

namespace aff::cli {

namespace {

int report_error(const char* cmd, const aff::error& e) {
    std::fprintf(stderr, "error: affordance model %s: %s\n", cmd, aff::error_string(e).c_str());
    return 1;
}

std::vector<int64_t> parse_grid(const std::string& s) {
    std::vector<int64_t> out;
    std::stringstream ss(s);
    std::string part;
    while (std::getline(ss, part, ',')) out.push_back(std::stoll(part));
    return out;
}

void add_input_options(CLI::App* c, tasks::model_input_options& o, std::string& grid) {
    c->add_option("--model", o.model, "Checkpoint folder (config.json, *.safetensors, tokenizer.json, ...)")->required();
    c->add_option("--image", o.image, "Image file (PNG/JPEG/...), taken at its own size");
    c->add_option("--prompt", o.prompt, "The user's text (after the image)");
    c->add_option("--device", o.device, "cpu | cuda | cuda:N (default cpu)");
    c->add_option("--dtype", o.dtype, "fp32 | bf16 | fp16 (default fp32)");
    c->add_option("--threads", o.threads, "CPU threads (default: all cores)");
    // Test-only inputs: bypass the tokenizer / image processor.
    c->add_option("--ids", o.ids_in, "test: input ids from a JSON file {\"ids\": [...]}")->group("");
    c->add_option("--pixels", o.pixels_in, "test: pixel values .npy [patches, values]")->group("");
    c->add_option("--grid", grid, "test: T,H,W of --pixels")->group("");
}

}  // namespace

void model_register(CLI::App& app, int& exit_code) {
    CLI::App* model = app.add_subcommand("model", "The local Qwen2.5-VL reasoner (libtorch): info, forward, generate");
    model->require_subcommand(1);

    {
        auto o = std::make_shared<tasks::model_info_options>();
        auto as_json = std::make_shared<bool>(false);
        CLI::App* c = model->add_subcommand("info", "Architecture, sizes, dtype, parameter count, special ids (no libtorch needed)");
        c->add_option("--model", o->model, "Checkpoint folder")->required();
        c->add_flag("--json", *as_json, "One JSON object on stdout");
        c->callback([o, as_json, &exit_code] {
            auto r = tasks::model_info(*o);
            if (!r) {
                exit_code = report_error("info", r.error());
                return;
            }
            std::fputs((*as_json ? tasks::model_info_json(*r) + "\n" : tasks::model_info_text(*r)).c_str(), stdout);
            exit_code = 0;
        });
    }
    {
        auto o = std::make_shared<tasks::model_forward_options>();
        auto grid = std::make_shared<std::string>();
        CLI::App* c = model->add_subcommand("forward", "Logits of every position of one user turn, as float32 .npy [seq, vocab]");
        add_input_options(c, *o, *grid);
        c->add_option("--out", o->out, "Logits .npy (float32 [sequence, vocab])")->required();
        c->add_option("--ids-out", o->ids_out, "Input ids as JSON {\"ids\": [...]}");
        c->callback([o, grid, &exit_code] {
            if (!grid->empty()) o->grid_thw = parse_grid(*grid);
            auto r = tasks::model_forward(*o);
            if (!r) {
                exit_code = report_error("forward", r.error());
                return;
            }
            std::fprintf(stderr, "affordance model forward: %zu tokens x %lld logits -> %s (load %.2f s, forward %.2f s)\n",
                         r->ids.size(), (long long)r->vocab, o->out.c_str(), r->load_s, r->run_s);
            exit_code = 0;
        });
    }
    {
        auto o = std::make_shared<tasks::model_generate_options>();
        auto grid = std::make_shared<std::string>();
        auto as_json = std::make_shared<bool>(false);
        auto no_cache = std::make_shared<bool>(false);
        CLI::App* c = model->add_subcommand("generate", "Generate the assistant's answer to one user turn");
        add_input_options(c, *o, *grid);
        c->add_option("--max-new-tokens", o->sample.max_new_tokens, "At most this many new tokens (default 256)");
        c->add_option("--temperature", o->sample.temperature, "0 = greedy (default 0)");
        c->add_option("--top-p", o->sample.top_p, "Nucleus sampling (default 1 = off)");
        c->add_option("--top-k", o->sample.top_k, "Top-k sampling (default 0 = off)");
        c->add_option("--seed", o->sample.seed, "Sampling seed (default 0)");
        c->add_flag("--json", *as_json, "{\"ids\": [...], \"text\": \"...\"} of the new tokens on stdout");
        c->add_flag("--no-kv-cache", *no_cache, "test: recompute the whole sequence at every step")->group("");
        c->add_option("--batch-copies", o->batch_copies, "test: the prompt this many times in one batch")->group("");
        c->callback([o, grid, as_json, no_cache, &exit_code] {
            if (!grid->empty()) o->grid_thw = parse_grid(*grid);
            o->sample.use_cache = !*no_cache;
            auto r = tasks::model_generate(*o);
            if (!r) {
                exit_code = report_error("generate", r.error());
                return;
            }
            for (size_t i = 0; i < r->outputs.size(); ++i) {
                if (*as_json) {
                    nlohmann::ordered_json j;
                    j["ids"] = r->outputs[i].ids;
                    j["text"] = r->texts[i];
                    j["stopped"] = r->outputs[i].stopped;
                    std::printf("%s\n", j.dump().c_str());
                } else {
                    std::printf("%s\n", r->texts[i].c_str());
                }
            }
            size_t n = 0;
            for (const auto& g : r->outputs) n += g.ids.size();
            std::fprintf(stderr, "affordance model generate: %zu prompt tokens, %zu new (load %.2f s, generate %.2f s)\n",
                         r->prompt_ids.size(), n, r->load_s, r->run_s);
            exit_code = 0;
        });
    }
}

}  // namespace aff::cli
