// response.h - parsing what an Affordance-R1-style reasoner writes:
//   <think> ... </think> <rethink> ... </rethink> <answer> [{"bbox_2d": [x1,y1,x2,y2],
//   "point_2d": [x,y], "affordance": "hold"}, ...] </answer>
//
// Tolerant of real model output (ref: tests/fixtures/affordance-r1-outputs): missing closing tags,
// text before/after the tags, repeated blocks, whitespace anywhere. Every block reports its state
// (none / truncated / complete) and byte offsets into the ORIGINAL text, so a UI can highlight it and
// a reward can consume the status instead of re-parsing.
//
// Block rules (ours, documented in docs/reward.md):
//  - a block opens at the FIRST occurrence of its opening tag;
//  - it is complete when its closing tag follows before the next opening tag of any block (or the end);
//  - otherwise it is truncated and its content runs to the next opening tag (or the end of the text);
//  - later occurrences of the same opening tag are counted (`repeats`) and reported, not used.
//
// The answer's JSON is parsed by a small strict JSON parser (RFC 8259, plus Python's NaN / Infinity /
// -Infinity literals, which the reference's json.loads accepts), with a nesting limit; its errors
// carry the byte offset in the original text. Items keep unknown keys (as JSON text).
//
// Coordinates are whatever the model wrote (for Affordance-R1: the 840x840 model space).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aff/geometry.h"
#include "aff/status.h"

namespace aff {

enum class block_state { none, truncated, complete };
const char* block_state_name(block_state s);  // "none" | "truncated" | "complete"

struct text_block {
    block_state state = block_state::none;
    size_t open = 0;           // offset of '<' of the opening tag
    size_t content_begin = 0;  // first byte after the opening tag
    size_t content_end = 0;    // one past the last content byte (the closing tag's '<', or the cut)
    size_t close_end = 0;      // one past the closing tag ('>'), == content_end when truncated
    int repeats = 0;           // further occurrences of the opening tag, not used
    std::string_view content(std::string_view text) const {
        return state == block_state::none ? std::string_view() : text.substr(content_begin, content_end - content_begin);
    }
};

// One answer item. Each known key is recorded with whether it had the expected shape.
struct answer_item {
    bool has_bbox = false, bbox_ok = false;    // key present; value is a list of 4 numbers
    bool has_point = false, point_ok = false;  // key present; value is a list of 2 numbers
    bool has_affordance = false, affordance_ok = false;  // key present; value is a string
    aff::box bbox;
    aff::point point;
    std::string affordance;
    std::string extra_json;  // unknown keys as a JSON object text, "" when none
    size_t offset = 0;       // byte offset of the item in the original text
};

struct answer_parse {
    bool json_ok = false;     // the answer content is valid JSON
    bool is_list = false;     // ... and a list (else: an object, a string, ...)
    size_t top_level_size = 0;  // len() of the JSON value as Python sees it (list items, object keys, string chars)
    std::vector<answer_item> items;  // list items that are objects (or the object itself, when not a list)
    int non_object_items = 0;        // list items that are not objects
    error diagnostic;                // when !json_ok: what and where (column = byte offset in the text)
};

// Notes, in this order (X: think | rethink | answer; N: a count):
//   per block: "no <X> block" | "missing </X>"; "N <X> blocks: the first is used"; "stray </X>" or
//   "N stray </X>" (a closing tag that closes nothing: no open block of its kind since the last opening
//   tag); then "blocks out of order: <X> before <Y>"; "text before <X>", "text between </X> and <Y>",
//   "text after </X>" (or "... the unclosed <X> block"; whitespace is Python's \s); for the answer:
//   "the answer is not valid JSON (byte N)", "the answer is an object, not a list" (a string, an
//   integer...), "the answer list is empty", "N answer items are not an object".
// The answer content is trimmed of whitespace as the reference's r'<answer>\s*(.*?)\s*</answer>' does
// (Python's Unicode \s, wider than JSON whitespace) before it is parsed.
struct response {
    text_block think, rethink, answer;
    answer_parse parsed;              // valid only when answer.state != none
    std::vector<std::string> notes;   // human-readable findings ("missing </think>", "2 <answer> blocks"...)
};

// Parses a whole response. Never fails: problems are reported in the result. Linear time; bounded
// memory (the nesting limit is 512).
response response_parse(std::string_view text);

// Parses a JSON text holding the answer list (used for EasyR1 `solution` strings too). The column of a
// diagnostic is relative to `json`, plus `base_offset`.
answer_parse answer_parse_json(std::string_view json, size_t base_offset = 0);

}  // namespace aff
