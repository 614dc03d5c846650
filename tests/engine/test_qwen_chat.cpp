// engine.qwen_chat: the Qwen2.5-VL chat template (expected strings written by hand from
// chat_template.json's Jinja, list content, add_generation_prompt=true), Affordance-R1's TRAIN form
// (string content, "<image>" replaced), the image-pad expansion and its errors, and - on the real
// tokenizer.json when present - the prompt ids published in docs/reference/qwen2-tokenizer.md.
#include <cstdio>
#include <string>
#include <vector>

#include "aff/qwen_chat.h"
#include "check.h"

using ids = std::vector<int32_t>;

namespace {

// A tokenizer with only the bytes (id = byte value... through GPT-2's byte symbols) and Qwen's
// vision/chat tokens at ids 1000+, so that pads can be counted without the real vocabulary.
std::string byte_symbol(int b) {
    uint32_t next = 256, c = 0;
    for (int k = 0; k <= b; ++k) {
        bool keep = (k >= 33 && k <= 126) || (k >= 161 && k <= 172) || k >= 174;
        c = keep ? uint32_t(k) : next++;
    }
    std::string s;
    if (c < 0x80) {
        if (c == '"' || c == '\\') s += '\\';
        s += char(c);
    } else {
        s += char(0xC0 | (c >> 6));
        s += char(0x80 | (c & 0x3F));
    }
    return s;
}

aff::tokenizer small_tokenizer(bool with_image_pad = true) {
    std::string vocab;
    for (int b = 0; b < 256; ++b) vocab += (b ? ", \"" : "\"") + byte_symbol(b) + "\": " + std::to_string(b);
    std::string added = R"([{"id": 1000, "content": "<|im_start|>", "special": true, "normalized": false},
        {"id": 1001, "content": "<|im_end|>", "special": true, "normalized": false},
        {"id": 1002, "content": "<|vision_start|>", "special": true, "normalized": false},
        {"id": 1003, "content": "<|vision_end|>", "special": true, "normalized": false})";
    if (with_image_pad)
        added += R"(, {"id": 1004, "content": "<|image_pad|>", "special": true, "normalized": false})";
    added += "]";
    std::string json = R"({"added_tokens": )" + added + R"(, "normalizer": {"type": "NFC"},
      "pre_tokenizer": {"type": "Sequence", "pretokenizers": [{"type": "Split", "pattern": {"Regex": "(?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\\r\\n\\p{L}\\p{N}]?\\p{L}+|\\p{N}| ?[^\\s\\p{L}\\p{N}]+[\\r\\n]*|\\s*[\\r\\n]+|\\s+(?!\\S)|\\s+"}, "behavior": "Isolated", "invert": false}, {"type": "ByteLevel", "add_prefix_space": false, "trim_offsets": false, "use_regex": false}]},
      "decoder": {"type": "ByteLevel"}, "model": {"type": "BPE", "vocab": {)" +
                       vocab + R"(}, "merges": []}})";
    auto t = aff::tokenizer_load(json, "small.json");
    if (!t) {
        std::printf("%s\n", aff::error_string(t.error()).c_str());
        std::abort();
    }
    return t.value();
}

size_t count(const ids& v, int32_t id) {
    size_t n = 0;
    for (int32_t x : v) n += x == id;
    return n;
}

}  // namespace

TEST(inference_prompt_as_the_template_renders_it) {
    CHECK_EQ(aff::qwen_chat_prompt({aff::chat_image(), aff::chat_text("What part can be held?")}),
             "<|im_start|>system\nYou are a helpful assistant.<|im_end|>\n"
             "<|im_start|>user\n<|vision_start|><|image_pad|><|vision_end|>What part can be held?<|im_end|>\n"
             "<|im_start|>assistant\n");
    CHECK_EQ(
        aff::qwen_chat_prompt(
            {aff::chat_text("A"), aff::chat_image(), aff::chat_text("B"), aff::chat_image()}, "Be brief."),
        "<|im_start|>system\nBe brief.<|im_end|>\n<|im_start|>user\n"
        "A<|vision_start|><|image_pad|><|vision_end|>B<|vision_start|><|image_pad|><|vision_end|><|im_end|>\n"
        "<|im_start|>assistant\n");
    CHECK_EQ(aff::qwen_chat_prompt({}),
             "<|im_start|>system\nYou are a helpful assistant.<|im_end|>\n"
             "<|im_start|>user\n<|im_end|>\n<|im_start|>assistant\n");
}

TEST(train_prompt_replaces_every_image_tag) {
    CHECK_EQ(aff::qwen_chat_prompt_train("<image>\nPlease answer \"x\"."),
             "<|im_start|>system\nYou are a helpful assistant.<|im_end|>\n"
             "<|im_start|>user\n<|vision_start|><|image_pad|><|vision_end|>\nPlease answer \"x\".<|im_end|>\n"
             "<|im_start|>assistant\n");
    CHECK_EQ(aff::qwen_chat_prompt_train("<image><image>x<image", "S"),
             "<|im_start|>system\nS<|im_end|>\n<|im_start|>user\n"
             "<|vision_start|><|image_pad|><|vision_end|><|vision_start|><|image_pad|><|vision_end|>x<image<|"
             "im_end|>\n"
             "<|im_start|>assistant\n");
}

TEST(image_pads_expand_to_merged_patches) {
    aff::tokenizer t = small_tokenizer();
    // 840x840 at patch 14: grid 60x60, merge 2 -> 900 tokens; 308x224: grid 22x16 -> 88.
    auto r = aff::qwen_chat_encode(t, {aff::chat_image(), aff::chat_text("hi"), aff::chat_image()},
                                   {{1, 60, 60}, {1, 22, 16}}, 2);
    REQUIRE(r);
    const ids& v = r.value();
    CHECK_EQ(count(v, 1004), size_t(900 + 88));
    // Order: ... <|vision_start|> 900 pads <|vision_end|> h i <|vision_start|> 88 pads <|vision_end|> ...
    size_t first = 0;
    while (first < v.size() && v[first] != 1004) ++first;
    REQUIRE(first > 0 && first + 900 < v.size());
    CHECK_EQ(v[first - 1], 1002);
    CHECK_EQ(v[first + 899], 1004);
    CHECK_EQ(v[first + 900], 1003);
    CHECK_EQ(v[first + 901], int32_t('h'));
    CHECK_EQ(v[first + 902], int32_t('i'));
    CHECK_EQ(v[first + 903], 1002);
    CHECK_EQ(v[first + 904 + 88], 1003);
    // The generation prompt tail: <|im_end|> \n <|im_start|> a s s i s t a n t \n (no merges here).
    ids tail(v.end() - 13, v.end());
    CHECK(tail == (ids{1001, 10, 1000, 'a', 's', 's', 'i', 's', 't', 'a', 'n', 't', 10}));
    auto n = aff::qwen_chat_image_tokens({2, 4, 6}, 2);
    REQUIRE(n);
    CHECK_EQ(n.value(), int64_t(12));
}

TEST(image_pad_errors_name_the_field) {
    aff::tokenizer t = small_tokenizer();
    ids one = aff::tokenizer_encode(t, aff::qwen_chat_prompt({aff::chat_image()}));
    auto too_many = aff::qwen_chat_expand_image_pads(t, one, {{1, 2, 2}, {1, 2, 2}}, 2);
    REQUIRE(!too_many);
    CHECK(too_many.error().code == aff::errc::size_mismatch);
    CHECK_EQ(too_many.error().field, "image_grid_thw");
    auto odd = aff::qwen_chat_expand_image_pads(t, one, {{1, 3, 3}}, 2);
    REQUIRE(!odd);
    CHECK(odd.error().code == aff::errc::invalid_argument);
    CHECK_EQ(odd.error().field, "image_grid_thw[0]");
    auto zero = aff::qwen_chat_expand_image_pads(t, one, {{1, 0, 4}}, 2);
    REQUIRE(!zero);
    CHECK_EQ(zero.error().field, "image_grid_thw[0]");
    auto merge = aff::qwen_chat_expand_image_pads(t, one, {{1, 2, 2}}, 0);
    REQUIRE(!merge);
    CHECK_EQ(merge.error().field, "spatial_merge_size");
    // A pad the user typed counts as an image: the counts disagree.
    ids typed = aff::tokenizer_encode(t, aff::qwen_chat_prompt({aff::chat_text("<|image_pad|>")}));
    CHECK(!aff::qwen_chat_expand_image_pads(t, typed, {}, 2));
    auto no_pad = aff::qwen_chat_expand_image_pads(small_tokenizer(false), one, {{1, 2, 2}}, 2);
    REQUIRE(!no_pad);
    CHECK(no_pad.error().code == aff::errc::missing_field);
}

#ifdef AFF_QWEN_TOKENIZER_JSON
TEST(real_vocabulary_prompt_ids) {
    std::string text;
    if (FILE* f = std::fopen(AFF_QWEN_TOKENIZER_JSON, "rb")) {
        char buf[1 << 16];
        size_t n;
        while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
        std::fclose(f);
    }
    auto t = aff::tokenizer_load(text, AFF_QWEN_TOKENIZER_JSON);
    REQUIRE(t);
    ids v = aff::tokenizer_encode(
        *t, aff::qwen_chat_prompt(
                {aff::chat_image(),
                 aff::chat_text("Please answer "
                                "\"what part of the mug can be held\" with bboxs and points.")}));
    // System/user prefix up to the image, the text, and the generation prompt tail
    // (docs/reference/qwen2-tokenizer.md, "Vectors").
    ids want = {151644, 8948,   198, 2610, 525,    264,    10950,  17847,  13,    151645,
                198,    151644, 872, 198,  151652, 151655, 151653, 5501,   4226,  330,
                12555,  949,    315, 279,  51489,  646,    387,    5644,   1,     448,
                29749,  82,     323, 3501, 13,     151645, 198,    151644, 77091, 198};
    CHECK(v == want);
    auto full = aff::qwen_chat_expand_image_pads(*t, v, {{1, 4, 6}}, 2);
    REQUIRE(full);
    CHECK_EQ(full.value().size(), want.size() + 5);
}
#endif

AFF_TEST_MAIN()
