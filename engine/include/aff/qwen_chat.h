// qwen_chat.h - the Qwen2.5-VL chat template for our prompts, and the expansion of image pads.
//
//   std::string p = aff::qwen_chat_prompt({aff::chat_image(), aff::chat_text("What part can be held?")});
//   // "<|im_start|>system\nYou are a helpful assistant.<|im_end|>\n<|im_start|>user\n"
//   // "<|vision_start|><|image_pad|><|vision_end|>What part can be held?<|im_end|>\n<|im_start|>assistant\n"
//   std::vector<int32_t> ids = aff::tokenizer_encode(tok, p);
//   aff::result<std::vector<int32_t>> full =
//       aff::qwen_chat_expand_image_pads(tok, ids, {{1, 30, 30}}, 2);   // 30*30/4 = 225 pads
//   // or in one step: aff::qwen_chat_encode(tok, items, grids, merge_size)
//
// The inference form (qwen_chat_prompt) renders one user turn the way Qwen2.5-VL-Instruct's
// chat_template.json does for list content with add_generation_prompt=true: the system turn (the
// default "You are a helpful assistant." unless one is given), then the user's images
// (<|vision_start|><|image_pad|><|vision_end|>, no newline after) and texts in the order given, then
// "<|im_end|>\n<|im_start|>assistant\n". add_vision_id is off (no "Picture 1: ").
// ref: chat_template.json of Qwen/Qwen2.5-VL-7B-Instruct; docs/reference/qwen2-tokenizer.md.
//
// The TRAIN form (qwen_chat_prompt_train) is Affordance-R1's (its EasyR1 fork, verl/utils/rl_dataset.py):
// the user content is one string, normally "<image>\n" + text; it is rendered as a string content and
// every "<image>" becomes <|vision_start|><|image_pad|><|vision_end|> (so a newline follows the image).
//
// Image pads: each <|image_pad|> id stands for one image and becomes grid_t*grid_h*grid_w / merge^2
// copies (the merged patches the vision tower emits; merge = vision_config.spatial_merge_size, 2 in
// Qwen2.5-VL). All ids come from the tokenizer; errors (aff::result) when the tokenizer lacks a token,
// when the number of pads and of grids disagree, or when a grid does not divide by merge^2.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aff/status.h"
#include "aff/tokenizer.h"

namespace aff {

// ref: Qwen2.5-VL chat_template.json (the system message it adds when the first turn is not system).
inline constexpr const char* k_qwen_default_system = "You are a helpful assistant.";

// One item of a user turn: an image (its place in the text) or a text.
struct chat_item {
    bool image = false;
    std::string text;
};
inline chat_item chat_image() {
    return chat_item{true, {}};
}
inline chat_item chat_text(std::string text) {
    return chat_item{false, std::move(text)};
}

// An image's grid in patches (image_grid_thw of the image processor).
struct image_grid {
    int64_t t = 1, h = 0, w = 0;
};

// The inference prompt: system turn, one user turn with `items` in order, the generation prompt.
std::string qwen_chat_prompt(const std::vector<chat_item>& items,
                             std::string_view system = k_qwen_default_system);
// The TRAIN prompt: `user_text` as a string content ("<image>\n..."), every "<image>" replaced.
std::string qwen_chat_prompt_train(std::string_view user_text,
                                   std::string_view system = k_qwen_default_system);

// Number of pads an image of `grid` takes: t*h*w / merge^2; an error when a size is < 1 or it does not
// divide.
result<int64_t> qwen_chat_image_tokens(const image_grid& grid, int64_t merge_size, size_t index = 0);
// `ids` with the k-th <|image_pad|> replaced by qwen_chat_image_tokens(grids[k]) copies of it.
result<std::vector<int32_t>> qwen_chat_expand_image_pads(const tokenizer& tok,
                                                         const std::vector<int32_t>& ids,
                                                         const std::vector<image_grid>& grids,
                                                         int64_t merge_size);
// qwen_chat_prompt + tokenizer_encode + qwen_chat_expand_image_pads.
result<std::vector<int32_t>> qwen_chat_encode(const tokenizer& tok, const std::vector<chat_item>& items,
                                              const std::vector<image_grid>& grids, int64_t merge_size,
                                              std::string_view system = k_qwen_default_system);

}  // namespace aff
