// tokenize.h - `affordance tokenize` as a library function: load a Hugging Face tokenizer.json (a
// file, or DIR/tokenizer.json of a checkpoint folder), then encode a text or decode ids. No printing
// here: the CLI (cli/tokenize_cmd.cpp) prints the report; other commands reuse the loaders.
//
//   aff::native::tokenize_request rq;
//   rq.model_dir = "Qwen2.5-VL-7B-Instruct";   // or rq.tokenizer_file = ".../tokenizer.json"
//   rq.text = "Hello";                         // or rq.decode = "9707,11"
//   aff::result<aff::native::tokenize_report> r = aff::native::tokenize_run(rq);
//
// Errors name the file and field: a missing file, a tokenizer.json the engine does not implement
// (another model type, another pre-tokenizer), an id in `decode` that is not a number or that the
// tokenizer does not know.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "aff/status.h"
#include "aff/tokenizer.h"

namespace aff::native {

// Reads and parses a tokenizer.json file.
result<tokenizer> tokenizer_load_file(const std::string& path);
// DIR/tokenizer.json of a Hugging Face checkpoint folder.
result<tokenizer> tokenizer_load_model_dir(const std::string& dir);

struct tokenize_request {
    std::string model_dir;              // a checkpoint folder holding tokenizer.json, or
    std::string tokenizer_file;         // the tokenizer.json itself (exactly one of the two)
    std::optional<std::string> text;    // encode this text (added/special tokens in it are matched), or
    std::optional<std::string> decode;  // decode these ids: integers separated by commas and/or spaces
    bool chat = false;          // encode the Qwen2.5-VL chat prompt of one user turn (image, then text)
    bool skip_special = false;  // decode: drop special tokens
};

struct tokenize_token {
    int32_t id = 0;
    std::string token;  // as tokenizer.json writes it ("Ġworld", "<|im_end|>")
    std::string text;   // what it decodes to on its own (UTF-8, U+FFFD where a byte sequence is cut)
    bool special = false;
};

struct tokenize_report {
    std::string tokenizer_file;
    size_t vocab_size = 0;
    bool decoded = false;  // true for --decode
    std::string text;      // the text encoded (the rendered prompt with chat), or the decoded text
    std::vector<int32_t> ids;
    std::vector<tokenize_token> tokens;
};

result<tokenize_report> tokenize_run(const tokenize_request& rq);

// "1, 2 3" -> {1, 2, 3}; an error naming `field` and the bad item otherwise.
result<std::vector<int32_t>> tokenize_parse_ids(const std::string& list, const std::string& field);

}  // namespace aff::native
