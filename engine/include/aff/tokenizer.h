// tokenizer.h - the byte-level BPE tokenizer of the Qwen2 family (Qwen2, Qwen2.5, Qwen2.5-VL, Qwen3),
// loaded from a Hugging Face tokenizer.json, encoding and decoding exactly as HF `tokenizers` does.
//
//   aff::result<aff::tokenizer> t = aff::tokenizer_load(json_text, "DIR/tokenizer.json");
//   if (!t) { std::fprintf(stderr, "%s\n", aff::error_string(t.error()).c_str()); return 1; }
//   std::vector<int32_t> ids = aff::tokenizer_encode(*t, "<|im_start|>user\nHello<|im_end|>");
//   std::string text = aff::tokenizer_decode(*t, ids);                 // == the input
//   int32_t pad = aff::tokenizer_token_id(*t, "<|image_pad|>");        // -1 when absent
//
// What a tokenizer.json must hold (anything else is refused with the field named, never tokenized
// differently): model.type "BPE" with vocab (token -> id), merges ("a b" strings or ["a","b"] pairs;
// the i-th merge has rank i), no dropout, no byte_fallback, empty continuing_subword_prefix /
// end_of_word_suffix; normalizer null or NFC; pre_tokenizer the Qwen2 one (a Sequence of Split with the
// Qwen2 pattern, behaviour Isolated, and ByteLevel without prefix space or regex); decoder ByteLevel;
// added_tokens with lstrip/rstrip (single_word is refused). Every id comes from the file; nothing is
// hard-coded. The vocabulary must hold the 256 byte symbols (GPT-2's bytes_to_unicode).
//
// Encode (ref: HF tokenizers' AddedVocabulary split + pipeline; docs/reference/qwen2-tokenizer.md):
//  1. added tokens (special or not) are split out first, leftmost-longest, on the raw text
//     (normalized=true ones after NFC); special tokens written in the text ARE matched;
//  2. NFC on the rest (when the normalizer says so);
//  3. the Qwen2 split (tokenizer_split_qwen2: the regex below as a hand-written state machine)
//       (?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\r\n\p{L}\p{N}]?\p{L}+|\p{N}| ?[^\s\p{L}\p{N}]+[\r\n]*|
//       \s*[\r\n]+|\s+(?!\S)|\s+
//     \p{L}, \p{N}: Unicode general categories; \s: the White_Space property (Unicode version in
//     tokenizer_unicode_version());
//  4. BPE on each piece's bytes by merge rank (lowest first, leftmost on ties), cached per piece.
// No BOS/EOS is added (Qwen2 adds none). Input bytes that are not valid UTF-8 are taken one by one as
// "other" characters (neither letter, number nor space) and still encode as their bytes, so decode
// gives them back.
//
// Decode: the tokens' strings concatenated, each mapped back through bytes_to_unicode (a token with a
// character outside that map, e.g. an added token's text, contributes its UTF-8 as is: HF's ByteLevel
// decoder), then UTF-8 with U+FFFD for each maximal invalid subsequence. skip_special drops the added
// tokens with special=true only. Ids the tokenizer does not know are skipped (as HF does); use
// tokenizer_token() to check ids first.
//
// A tokenizer is cheap to copy (shared, immutable data; the piece cache is internal and thread-safe).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "aff/status.h"

namespace aff {

namespace detail {
struct tokenizer_data;
}

struct tokenizer {
    std::shared_ptr<detail::tokenizer_data> data;  // null until tokenizer_load succeeded
};

// Parses a tokenizer.json. `file` names the input in error messages (error.file, error.field say where).
result<tokenizer> tokenizer_load(std::string_view json_text, const std::string& file);

// Token ids of `text` (added/special tokens written in the text are matched).
std::vector<int32_t> tokenizer_encode(const tokenizer& t, std::string_view text);
// Text of `ids`; unknown ids are skipped.
std::string tokenizer_decode(const tokenizer& t, const std::vector<int32_t>& ids, bool skip_special = false);

// Id of a vocabulary or added token given by its string as tokenizer.json writes it ("Ġthe",
// "<|im_end|>"); -1 if absent.
int32_t tokenizer_token_id(const tokenizer& t, std::string_view token);
// The string of an id as tokenizer.json writes it; empty when the id is unknown.
std::string tokenizer_token(const tokenizer& t, int32_t id);
// True for ids of added tokens with special=true.
bool tokenizer_is_special(const tokenizer& t, int32_t id);
// 1 + the largest id (vocabulary and added tokens): HF's get_vocab_size(with_added_tokens=true) when
// ids are contiguous. Qwen2.5's file: 151665.
size_t tokenizer_vocab_size(const tokenizer& t);

// The steps, for tests and tools.
// Pieces of the Qwen2 split of `text` (views into it). Concatenated, they give `text` back.
std::vector<std::string_view> tokenizer_split_qwen2(std::string_view text);
// Unicode NFC of UTF-8 `text` (invalid bytes are kept as they are).
std::string tokenizer_nfc(std::string_view text);
// The Unicode version of the character tables ("14.0.0").
const char* tokenizer_unicode_version();

}  // namespace aff
