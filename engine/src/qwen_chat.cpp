#include "aff/qwen_chat.h"

namespace aff {

namespace {

// Token strings of the template (ref: Qwen2.5-VL chat_template.json and tokenizer.json added_tokens).
constexpr const char* k_im_start = "<|im_start|>";
constexpr const char* k_im_end = "<|im_end|>";
constexpr const char* k_vision_start = "<|vision_start|>";
constexpr const char* k_image_pad = "<|image_pad|>";
constexpr const char* k_vision_end = "<|vision_end|>";

std::string image_block() {
    return std::string(k_vision_start) + k_image_pad + k_vision_end;
}

std::string system_turn(std::string_view system) {
    return std::string(k_im_start) + "system\n" + std::string(system) + k_im_end + "\n";
}

}  // namespace

std::string qwen_chat_prompt(const std::vector<chat_item>& items, std::string_view system) {
    std::string s = system_turn(system);
    s += std::string(k_im_start) + "user\n";
    for (const chat_item& it : items) s += it.image ? image_block() : it.text;
    s += std::string(k_im_end) + "\n" + k_im_start + "assistant\n";
    return s;
}

std::string qwen_chat_prompt_train(std::string_view user_text, std::string_view system) {
    std::string s = system_turn(system) + k_im_start + "user\n" + std::string(user_text) + k_im_end + "\n" +
                    k_im_start + "assistant\n";
    // Python's str.replace("<image>", ...): every occurrence, left to right, without rescanning.
    const std::string from = "<image>", to = image_block();
    std::string out;
    size_t pos = 0;
    for (size_t k; (k = s.find(from, pos)) != std::string::npos; pos = k + from.size())
        out += s.substr(pos, k - pos) + to;
    out += s.substr(pos);
    return out;
}

result<int64_t> qwen_chat_image_tokens(const image_grid& g, int64_t merge_size, size_t index) {
    const std::string field = "image_grid_thw[" + std::to_string(index) + "]";
    if (merge_size < 1)
        return make_error(errc::invalid_argument,
                          "spatial merge size must be >= 1, got " + std::to_string(merge_size),
                          "spatial_merge_size");
    if (g.t < 1 || g.h < 1 || g.w < 1 || g.t > (int64_t(1) << 20) || g.h > (int64_t(1) << 20) ||
        g.w > (int64_t(1) << 20))
        return make_error(errc::invalid_argument,
                          "image grid [" + std::to_string(g.t) + ", " + std::to_string(g.h) + ", " +
                              std::to_string(g.w) + "] must have sizes in [1, 2^20]",
                          field);
    const int64_t n = g.t * g.h * g.w, m2 = merge_size * merge_size;
    if (n % m2 != 0)
        return make_error(errc::invalid_argument,
                          "image grid [" + std::to_string(g.t) + ", " + std::to_string(g.h) + ", " +
                              std::to_string(g.w) + "] has " + std::to_string(n) +
                              " patches, not a multiple of merge^2 = " + std::to_string(m2),
                          field);
    return n / m2;
}

result<std::vector<int32_t>> qwen_chat_expand_image_pads(const tokenizer& tok,
                                                         const std::vector<int32_t>& ids,
                                                         const std::vector<image_grid>& grids,
                                                         int64_t merge_size) {
    const int32_t pad = tokenizer_token_id(tok, k_image_pad);
    if (pad < 0)
        return make_error(errc::missing_field,
                          "the tokenizer has no <|image_pad|> token: not a Qwen2-VL/Qwen2.5-VL tokenizer",
                          "added_tokens");
    size_t pads = 0;
    for (int32_t id : ids) pads += id == pad;
    if (pads != grids.size())
        return make_error(errc::size_mismatch,
                          "the prompt has " + std::to_string(pads) + " <|image_pad|> token(s) but " +
                              std::to_string(grids.size()) + " image grid(s) were given: one image per pad",
                          "image_grid_thw");
    std::vector<int64_t> counts;
    int64_t total = 0;
    for (size_t k = 0; k < grids.size(); ++k) {
        auto n = qwen_chat_image_tokens(grids[k], merge_size, k);
        if (!n) return n.error();
        counts.push_back(n.value());
        total += n.value();
    }
    std::vector<int32_t> out;
    out.reserve(ids.size() + size_t(total));
    size_t k = 0;
    for (int32_t id : ids) {
        if (id == pad)
            out.insert(out.end(), size_t(counts[k++]), pad);
        else
            out.push_back(id);
    }
    return out;
}

result<std::vector<int32_t>> qwen_chat_encode(const tokenizer& tok, const std::vector<chat_item>& items,
                                              const std::vector<image_grid>& grids, int64_t merge_size,
                                              std::string_view system) {
    return qwen_chat_expand_image_pads(tok, tokenizer_encode(tok, qwen_chat_prompt(items, system)), grids,
                                       merge_size);
}

}  // namespace aff
