// Private: a small, fast, allocation-light JSON parser for model answers and EasyR1 solution strings.
//
// Why not nlohmann: the reward scores hundreds of thousands of short responses a second, and the
// reference profile must see the value exactly as Python's json.loads does (NaN / Infinity /
// -Infinity accepted, duplicate keys: last wins, integers kept apart from floats, big integers).
//
// The DOM lives in one flat vector of nodes owned by `json_doc`; strings are decoded into one buffer.
// Nesting deeper than `max_depth` is an error (Python raises RecursionError near 1000; we stop at 512).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace aff::detail {

enum class jtype : uint8_t { null, boolean, integer, number, string, array, object };
// "null", "a boolean", "an integer", "a number", "a string", "an array", "an object" (for messages).
const char* jtype_name(jtype t);

struct jnode {
    jtype type = jtype::null;
    bool b = false;
    bool big = false;        // integer outside int64 (its value is kept as a double in `d`, and its
                             // literal digits, sign included, as [str_begin, str_begin + str_len))
    int64_t i = 0;           // integer value
    double d = 0;            // number value (also set for integers)
    uint32_t str_begin = 0;  // string value: [str_begin, str_begin + str_len) in json_doc::strings
    uint32_t str_len = 0;
    uint32_t first_child = 0;  // arrays/objects: index of the first child node, children are chained
    uint32_t next = 0;         // next sibling (0 = none; node 0 is always the root)
    uint32_t count = 0;        // arrays: elements; objects: distinct keys (after last-wins)
    uint32_t key_begin = 0;    // for object members: the key, in json_doc::strings
    uint32_t key_len = 0;
    uint32_t offset = 0;       // byte offset of the value in the parsed text
};

struct json_doc {
    std::vector<jnode> nodes;  // nodes[0] is the root after a successful parse
    std::string strings;
    bool ok = false;
    size_t error_offset = 0;
    std::string error_message;
    std::vector<uint32_t> scratch;  // parser work space (open containers, object members), kept for reuse

    const jnode& root() const { return nodes[0]; }
    std::string_view str(const jnode& n) const { return std::string_view(strings).substr(n.str_begin, n.str_len); }
    std::string_view key(const jnode& n) const { return std::string_view(strings).substr(n.key_begin, n.key_len); }
    // Object lookup by key (the last duplicate wins); nullptr when absent or not an object.
    const jnode* find(const jnode& obj, std::string_view key) const;
    // Children in order (arrays: elements; objects: members, duplicates removed, first-seen key order
    // with the last value, as a Python dict).
    template <class F>
    void for_each(const jnode& parent, F&& f) const {
        for (uint32_t c = parent.first_child; c != 0; c = nodes[c].next) f(nodes[c]);
    }
};

struct json_options {
    bool python_literals = true;  // accept NaN, Infinity, -Infinity (json.loads does)
    int max_depth = 512;
    // Integers with more digits (sign excluded) are rejected, as Python's int() does by default
    // (sys.get_int_max_str_digits() == 4300 since 3.11 / 3.10.7 / 3.9.14). 0: no limit.
    int max_int_digits = 4300;
};

// Parses `text` (leading/trailing whitespace allowed, nothing else after the value). Reuses `doc`'s
// storage. Returns doc.ok.
bool json_lite_parse(std::string_view text, json_doc& doc, const json_options& opt = {});

// Re-serialises a node as compact JSON (used to keep unknown keys verbatim-equivalent).
// The text is json.dumps(v, separators=(",", ":"), ensure_ascii=False) of the value Python would have
// parsed: duplicate keys removed, floats as repr() (1e+16, 0.0001, NaN, Infinity), non-ASCII kept as
// UTF-8, except lone surrogates, which are written as \uXXXX escapes so the output stays valid UTF-8.
std::string json_lite_dump(const json_doc& doc, const jnode& n);
// The same, appended to `out`.
void json_lite_append(std::string& out, const json_doc& doc, const jnode& n);
// Appends `s` (UTF-8 / WTF-8) as a JSON string literal, escaped as json_lite_dump does.
void json_lite_append_string(std::string& out, std::string_view s);

}  // namespace aff::detail
