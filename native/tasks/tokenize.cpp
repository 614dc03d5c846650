#include "tasks/tokenize.h"

#include <cerrno>
#include <cstdlib>

#include "aff/qwen_chat.h"
#include "io/files.h"

namespace aff::native {

result<tokenizer> tokenizer_load_file(const std::string& path) {
    result<std::string> text = file_read(path);
    if (!text) {
        error e = text.error();
        if (e.file.empty()) e.file = path;
        return e;
    }
    return tokenizer_load(text.value(), path);
}

result<tokenizer> tokenizer_load_model_dir(const std::string& dir) {
    if (!dir_exists(dir)) {
        error e = make_error(errc::io_error,
                             "the model folder does not exist: give a Hugging Face checkpoint folder");
        e.file = dir;
        return e;
    }
    const std::string path = path_join(dir, "tokenizer.json");
    if (!file_exists(path)) {
        error e =
            make_error(errc::io_error,
                       "the model folder has no tokenizer.json (a Hugging Face checkpoint ships one; or give "
                       "--tokenizer FILE)");
        e.file = path;
        return e;
    }
    return tokenizer_load_file(path);
}

result<std::vector<int32_t>> tokenize_parse_ids(const std::string& list, const std::string& field) {
    std::vector<int32_t> ids;
    size_t i = 0;
    size_t index = 0;
    while (i < list.size()) {
        while (i < list.size() && (list[i] == ',' || list[i] == ' ' || list[i] == '\t' || list[i] == '\n'))
            ++i;
        if (i >= list.size()) break;
        size_t j = i;
        while (j < list.size() && list[j] != ',' && list[j] != ' ' && list[j] != '\t' && list[j] != '\n') ++j;
        const std::string item = list.substr(i, j - i);
        char* end = nullptr;
        errno = 0;
        long long v = std::strtoll(item.c_str(), &end, 10);
        if (item.empty() || *end != '\0' || errno != 0 || v < 0 || v > 0x7FFFFFFF) {
            error e = make_error(errc::invalid_argument,
                                 "item " + std::to_string(index) + " \"" + item +
                                     "\" is not a token id (a non-negative integer); write ids as \"1,2,3\"",
                                 field);
            e.column = int64_t(i);
            return e;
        }
        ids.push_back(int32_t(v));
        ++index;
        i = j;
    }
    return ids;
}

result<tokenize_report> tokenize_run(const tokenize_request& rq) {
    if (rq.model_dir.empty() == rq.tokenizer_file.empty())
        return make_error(errc::invalid_argument, "give exactly one of --model DIR and --tokenizer FILE",
                          "--model");
    if (rq.text.has_value() == rq.decode.has_value())
        return make_error(errc::invalid_argument, "give exactly one of --text TEXT and --decode IDS",
                          "--text");
    if (rq.chat && !rq.text)
        return make_error(errc::invalid_argument, "--chat renders a prompt around --text TEXT", "--chat");
    const std::string file =
        rq.tokenizer_file.empty() ? path_join(rq.model_dir, "tokenizer.json") : rq.tokenizer_file;
    result<tokenizer> tok =
        rq.tokenizer_file.empty() ? tokenizer_load_model_dir(rq.model_dir) : tokenizer_load_file(file);
    if (!tok) return tok.error();
    const tokenizer& t = tok.value();

    tokenize_report rep;
    rep.tokenizer_file = file;
    rep.vocab_size = tokenizer_vocab_size(t);
    if (rq.decode) {
        result<std::vector<int32_t>> ids = tokenize_parse_ids(*rq.decode, "--decode");
        if (!ids) return ids.error();
        for (size_t k = 0; k < ids->size(); ++k) {
            const int32_t id = (*ids)[k];
            if (tokenizer_token(t, id).empty()) {
                error e = make_error(errc::unknown_id,
                                     "id " + std::to_string(id) + " (item " + std::to_string(k) +
                                         ") is not in the tokenizer (ids 0.." +
                                         std::to_string(rep.vocab_size - 1) + ", some may be unassigned)",
                                     "--decode");
                e.file = file;
                return e;
            }
        }
        rep.decoded = true;
        rep.ids = ids.value();
        rep.text = tokenizer_decode(t, rep.ids, rq.skip_special);
    } else {
        rep.text = rq.chat ? qwen_chat_prompt({chat_image(), chat_text(*rq.text)}) : *rq.text;
        rep.ids = tokenizer_encode(t, rep.text);
    }
    for (int32_t id : rep.ids) {
        tokenize_token tt;
        tt.id = id;
        tt.token = tokenizer_token(t, id);
        tt.text = tokenizer_decode(t, {id});
        tt.special = tokenizer_is_special(t, id);
        rep.tokens.push_back(std::move(tt));
    }
    return rep;
}

}  // namespace aff::native
