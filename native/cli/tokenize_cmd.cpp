// `affordance tokenize`: encode a text or decode ids with a Hugging Face tokenizer.json (the Qwen2
// byte-level BPE of Qwen2.5-VL checkpoints; docs/reasoner.md "Tokenizer").
//
//   affordance tokenize --model DIR | --tokenizer FILE --text TEXT [--chat] [--json]
//   affordance tokenize --model DIR | --tokenizer FILE --decode "1,2,3" [--skip-special] [--json]
//
// Text output, encode: the ids on one line, comma-separated (ready for --decode), then one line per
// token "id<TAB>token as tokenizer.json writes it<TAB>its text, JSON-escaped". Decode: the text.
// --json (format "affordance-tokenize" version 1): {"format", "version", "tokenizer": FILE,
// "vocab_size": N, "text": T, "ids": [...], "tokens": [{"id", "token", "text", "special"}...]}.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "tasks/tokenize.h"

namespace aff::cli {

void tokenize_register(CLI::App& app, int& exit_code) {
    auto rq = std::make_shared<native::tokenize_request>();
    auto text = std::make_shared<std::string>();
    auto decode = std::make_shared<std::string>();
    auto as_json = std::make_shared<bool>(false);
    CLI::App* c = app.add_subcommand("tokenize",
                                     "Encode a text or decode token ids with a Hugging Face tokenizer.json");
    auto* m = c->add_option("--model", rq->model_dir, "Checkpoint folder holding tokenizer.json");
    auto* f = c->add_option("--tokenizer", rq->tokenizer_file, "A tokenizer.json file");
    m->excludes(f);
    auto* t = c->add_option("--text", *text, "Text to encode (special tokens written in it are matched)");
    auto* d = c->add_option("--decode", *decode, "Ids to decode, e.g. \"9707,11,1879\"");
    t->excludes(d);
    c->add_flag("--chat", rq->chat,
                "Encode the Qwen2.5-VL chat prompt of one user turn: the image, then TEXT");
    c->add_flag("--skip-special", rq->skip_special, "Decode: leave special tokens out");
    c->add_flag("--json", *as_json, "Print a JSON report");
    c->callback([rq, text, decode, as_json, t, d, m, f, &exit_code] {
        if (m->count() + f->count() != 1 || t->count() + d->count() != 1) {
            std::fprintf(stderr,
                         "error: give --model DIR or --tokenizer FILE, and --text TEXT or --decode IDS\n");
            exit_code = 2;
            return;
        }
        native::tokenize_request r = *rq;
        if (t->count())
            r.text = *text;
        else
            r.decode = *decode;
        result<native::tokenize_report> rep = native::tokenize_run(r);
        if (!rep) {
            std::fprintf(stderr, "error: %s\n", error_string(rep.error()).c_str());
            exit_code = 1;
            return;
        }
        const auto h = nlohmann::json::error_handler_t::replace;
        if (*as_json) {
            nlohmann::ordered_json j;
            j["format"] = "affordance-tokenize";
            j["version"] = 1;
            j["tokenizer"] = rep->tokenizer_file;
            j["vocab_size"] = rep->vocab_size;
            j["text"] = rep->text;
            j["ids"] = rep->ids;
            nlohmann::ordered_json toks = nlohmann::ordered_json::array();
            for (const auto& k : rep->tokens)
                toks.push_back({{"id", k.id}, {"token", k.token}, {"text", k.text}, {"special", k.special}});
            j["tokens"] = toks;
            std::printf("%s\n", j.dump(-1, ' ', false, h).c_str());
        } else if (rep->decoded) {
            std::fwrite(rep->text.data(), 1, rep->text.size(), stdout);
            std::printf("\n");
        } else {
            std::string line;
            for (size_t k = 0; k < rep->ids.size(); ++k) line += (k ? "," : "") + std::to_string(rep->ids[k]);
            std::printf("%s\n", line.c_str());
            for (const auto& k : rep->tokens)
                std::printf("%d\t%s\t%s\n", k.id, k.token.c_str(),
                            nlohmann::json(k.text).dump(-1, ' ', false, h).c_str());
        }
        exit_code = 0;
    });
}

}  // namespace aff::cli
