// tokenizer_probe.cpp - a tiny driver of the engine's tokenizer for test_tokenizer_oracle.py.
//
//   tokenizer_probe TOKENIZER_JSON STRINGS_JSONL
//
// Loads TOKENIZER_JSON, then for every line {"text": T} of STRINGS_JSONL prints one line
// {"ids": tokenizer_encode(T), "decoded": tokenizer_decode(ids), "pieces": tokenizer_split_qwen2(T)}.
// On a load error prints error_string to stderr and exits 1.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "aff/tokenizer.h"
#include "io/files.h"

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: tokenizer_probe TOKENIZER_JSON STRINGS_JSONL\n");
        return 2;
    }
    auto text = aff::native::file_read(argv[1]);
    if (!text) {
        std::fprintf(stderr, "%s\n", aff::error_string(text.error()).c_str());
        return 1;
    }
    auto tok = aff::tokenizer_load(text.value(), argv[1]);
    if (!tok) {
        std::fprintf(stderr, "%s\n", aff::error_string(tok.error()).c_str());
        return 1;
    }
    auto lines = aff::native::file_read(argv[2]);
    if (!lines) {
        std::fprintf(stderr, "%s\n", aff::error_string(lines.error()).c_str());
        return 1;
    }
    int rc = 0;
    aff::native::for_each_line(lines.value(), [&](int64_t no, std::string_view line) {
        nlohmann::json in = nlohmann::json::parse(line, nullptr, false);
        if (in.is_discarded() || !in.contains("text") || !in["text"].is_string()) {
            std::fprintf(stderr, "%s:%lld: not a {\"text\": ...} line\n", argv[2],
                         static_cast<long long>(no));
            rc = 1;
            return false;
        }
        const std::string t = in["text"].get<std::string>();
        std::vector<int32_t> ids = aff::tokenizer_encode(tok.value(), t);
        nlohmann::json out;
        out["ids"] = ids;
        out["decoded"] = aff::tokenizer_decode(tok.value(), ids);
        nlohmann::json pieces = nlohmann::json::array();
        for (std::string_view p : aff::tokenizer_split_qwen2(t)) pieces.push_back(std::string(p));
        out["pieces"] = pieces;
        std::cout << out.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
        return true;
    });
    return rc;
}
