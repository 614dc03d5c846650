// response.cpp - the block scanner and answer reader of response.h.
//
// One left-to-right pass over the text finds the six tags (each starts with '<', so a memchr for '<'
// followed by a fixed comparison finds them; no tag is a substring of another at a '<'), applies the
// block rules of response.h and counts repeats and stray closing tags, in O(n) time and O(1) memory.
// The answer content is then trimmed (as Python's regex \s, see pytext.h) and read by json_lite.
#include "aff/response.h"

#include <cstring>
#include <string>
#include <utility>

#include "json_lite.h"
#include "pytext.h"

namespace aff {

const char* block_state_name(block_state s) {
    switch (s) {
        case block_state::none: return "none";
        case block_state::truncated: return "truncated";
        case block_state::complete: return "complete";
    }
    return "unknown";
}

namespace {

enum block_kind : int { k_think = 0, k_rethink = 1, k_answer = 2, k_count = 3 };
const char* const open_tag[k_count] = {"<think>", "<rethink>", "<answer>"};
const char* const close_tag[k_count] = {"</think>", "</rethink>", "</answer>"};

struct tag_match {
    int kind = -1;  // -1: not a tag
    bool closing = false;
    size_t len = 0;
};

// The tag starting at text[p] == '<', if any.
tag_match match_tag(std::string_view text, size_t p) {
    static const char* const names[k_count] = {"think>", "rethink>", "answer>"};
    static const size_t name_len[k_count] = {6, 8, 7};
    tag_match m;
    size_t q = p + 1;
    if (q < text.size() && text[q] == '/') {
        m.closing = true;
        ++q;
    }
    if (q >= text.size()) return m;
    int k = -1;
    switch (text[q]) {
        case 't': k = k_think; break;
        case 'r': k = k_rethink; break;
        case 'a': k = k_answer; break;
        default: return m;
    }
    const size_t n = name_len[k];
    if (text.size() - q < n || std::memcmp(text.data() + q, names[k], n) != 0) return m;
    m.kind = k;
    m.len = q + n - p;
    return m;
}

// Only whitespace (as Python's regex \s sees it) in t[begin, end).
bool blank(std::string_view t, size_t begin, size_t end) {
    while (begin < end) {
        const size_t n = detail::py_space_len(t, begin);
        if (n == 0 || begin + n > end) return false;
        begin += n;
    }
    return true;
}

bool is_number(const detail::jnode& n) { return n.type == detail::jtype::integer || n.type == detail::jtype::number; }

// A list of exactly `count` numbers, copied to `out`.
bool read_numbers(const detail::json_doc& doc, const detail::jnode& n, size_t count, double* out) {
    if (n.type != detail::jtype::array || n.count != count) return false;
    size_t k = 0;
    for (uint32_t c = n.first_child; c != 0; c = doc.nodes[c].next) {
        if (!is_number(doc.nodes[c])) return false;
        out[k++] = doc.nodes[c].d;
    }
    return true;
}

answer_item read_item(const detail::json_doc& doc, const detail::jnode& obj, size_t base_offset) {
    answer_item it;
    it.offset = base_offset + obj.offset;
    for (uint32_t c = obj.first_child; c != 0; c = doc.nodes[c].next) {
        const detail::jnode& v = doc.nodes[c];
        const std::string_view key = doc.key(v);
        if (key == "bbox_2d") {
            it.has_bbox = true;
            double b[4];
            if (read_numbers(doc, v, 4, b)) {
                it.bbox_ok = true;
                it.bbox = box{b[0], b[1], b[2], b[3]};
            }
        } else if (key == "point_2d") {
            it.has_point = true;
            double p[2];
            if (read_numbers(doc, v, 2, p)) {
                it.point_ok = true;
                it.point = point{p[0], p[1]};
            }
        } else if (key == "affordance") {
            it.has_affordance = true;
            if (v.type == detail::jtype::string) {
                it.affordance_ok = true;
                it.affordance = std::string(doc.str(v));
            }
        } else {
            it.extra_json.push_back(it.extra_json.empty() ? '{' : ',');
            detail::json_lite_append_string(it.extra_json, key);
            it.extra_json.push_back(':');
            detail::json_lite_append(it.extra_json, doc, v);
        }
    }
    if (!it.extra_json.empty()) it.extra_json.push_back('}');
    return it;
}

const char* type_phrase(detail::jtype t) {
    switch (t) {
        case detail::jtype::null: return "null";
        case detail::jtype::boolean: return "a boolean";
        case detail::jtype::integer: return "an integer";
        case detail::jtype::number: return "a number";
        case detail::jtype::string: return "a string";
        case detail::jtype::array: return "a list";
        case detail::jtype::object: return "an object";
    }
    return "a value";
}

// What the scan finds for one block kind beyond the text_block itself.
struct kind_stats {
    int opens = 0;
    int stray_closes = 0;
};

std::string plural(int n, const char* what) { return std::to_string(n) + " " + what; }

}  // namespace

namespace {

// answer_parse_json, also reporting the root's type (for the notes of response_parse).
answer_parse parse_answer(std::string_view json, size_t base_offset, detail::jtype* root_type) {
    // One document per thread, so that warm storage is reused from call to call.
    thread_local detail::json_doc doc;
    answer_parse out;
    if (!detail::json_lite_parse(json, doc)) {
        out.diagnostic = make_error(errc::parse_error,
                                    doc.error_message +
                                        "; write the answer as a JSON list such as [{\"bbox_2d\": [x1,y1,x2,y2], "
                                        "\"point_2d\": [x,y], \"affordance\": \"hold\"}]");
        out.diagnostic.column = int64_t(base_offset + doc.error_offset);
    } else {
        out.json_ok = true;
        const detail::jnode& root = doc.root();
        if (root_type) *root_type = root.type;
        switch (root.type) {
            case detail::jtype::array:
                out.is_list = true;
                out.top_level_size = root.count;
                for (uint32_t c = root.first_child; c != 0; c = doc.nodes[c].next) {
                    const detail::jnode& el = doc.nodes[c];
                    if (el.type == detail::jtype::object) out.items.push_back(read_item(doc, el, base_offset));
                    else ++out.non_object_items;
                }
                break;
            case detail::jtype::object:
                out.top_level_size = root.count;
                out.items.push_back(read_item(doc, root, base_offset));
                break;
            case detail::jtype::string: out.top_level_size = detail::py_len(doc.str(root)); break;
            default: break;  // Python's len() of a number, bool or None raises: 0
        }
    }
    // Do not keep the storage of a huge answer alive for the rest of the thread.
    if (doc.nodes.capacity() > (size_t(1) << 16) || doc.strings.capacity() > (size_t(1) << 20)) {
        doc = detail::json_doc();
    }
    return out;
}

}  // namespace

answer_parse answer_parse_json(std::string_view json, size_t base_offset) {
    return parse_answer(json, base_offset, nullptr);
}

response response_parse(std::string_view text) {
    response r;
    text_block* const blocks[k_count] = {&r.think, &r.rethink, &r.answer};
    kind_stats stats[k_count];
    int pending = -1;     // the first-occurrence block waiting for its closing tag
    int last_open = -1;   // kind of the latest opening tag (any occurrence)
    bool consumed = true; // the latest opening tag has had its closing tag
    const size_t n = text.size();
    size_t pos = 0;
    while (pos < n) {
        const void* hit = std::memchr(text.data() + pos, '<', n - pos);
        if (!hit) break;
        const size_t p = size_t(static_cast<const char*>(hit) - text.data());
        const tag_match m = match_tag(text, p);
        if (m.kind < 0) {
            pos = p + 1;
            continue;
        }
        const int k = m.kind;
        if (!m.closing) {
            if (pending >= 0) {  // cut by this opening tag
                text_block& b = *blocks[pending];
                b.state = block_state::truncated;
                b.content_end = b.close_end = p;
                pending = -1;
            }
            if (++stats[k].opens == 1) {
                text_block& b = *blocks[k];
                b.open = p;
                b.content_begin = p + m.len;
                pending = k;
            } else {
                ++blocks[k]->repeats;
            }
            last_open = k;
            consumed = false;
        } else if (last_open == k && !consumed) {
            consumed = true;
            if (pending == k) {
                text_block& b = *blocks[k];
                b.state = block_state::complete;
                b.content_end = p;
                b.close_end = p + m.len;
                pending = -1;
            }
        } else {
            ++stats[k].stray_closes;
        }
        pos = p + m.len;
    }
    if (pending >= 0) {
        text_block& b = *blocks[pending];
        b.state = block_state::truncated;
        b.content_end = b.close_end = n;
    }

    // Notes, block by block, then the layout.
    for (int k = 0; k < k_count; ++k) {
        const text_block& b = *blocks[k];
        if (b.state == block_state::none) r.notes.push_back(std::string("no ") + open_tag[k] + " block");
        if (b.state == block_state::truncated) r.notes.push_back(std::string("missing ") + close_tag[k]);
        if (b.repeats > 0)
            r.notes.push_back(plural(b.repeats + 1, open_tag[k]) + " blocks: the first is used");
        if (stats[k].stray_closes > 0)
            r.notes.push_back(stats[k].stray_closes == 1 ? std::string("stray ") + close_tag[k]
                                                         : plural(stats[k].stray_closes, "stray ") + close_tag[k]);
    }
    int order[k_count];
    int used = 0;
    for (int k = 0; k < k_count; ++k)
        if (blocks[k]->state != block_state::none) order[used++] = k;
    for (int a = 1; a < used; ++a)  // insertion sort by position (at most 3)
        for (int b = a; b > 0 && blocks[order[b]]->open < blocks[order[b - 1]]->open; --b) std::swap(order[b], order[b - 1]);
    for (int a = 1; a < used; ++a) {
        if (order[a] < order[a - 1]) {
            r.notes.push_back(std::string("blocks out of order: ") + open_tag[order[a - 1]] + " before " +
                              open_tag[order[a]]);
            break;
        }
    }
    auto end_name = [&](int k) {
        return blocks[k]->state == block_state::complete ? std::string(close_tag[k])
                                                         : std::string("the unclosed ") + open_tag[k] + " block";
    };
    if (used > 0) {
        if (!blank(text, 0, blocks[order[0]]->open))
            r.notes.push_back(std::string("text before ") + open_tag[order[0]]);
        for (int a = 1; a < used; ++a) {
            const text_block& prev = *blocks[order[a - 1]];
            if (!blank(text, prev.close_end, blocks[order[a]]->open))
                r.notes.push_back("text between " + end_name(order[a - 1]) + " and " + open_tag[order[a]]);
        }
        if (!blank(text, blocks[order[used - 1]]->close_end, n))
            r.notes.push_back("text after " + end_name(order[used - 1]));
    }

    if (r.answer.state != block_state::none) {
        size_t b = r.answer.content_begin, e = r.answer.content_end;
        // Trimmed as the reference's r'<answer>\s*(.*?)\s*</answer>' does (Python's \s, not JSON's).
        for (size_t s; b < e && (s = detail::py_space_len(text, b)) != 0 && b + s <= e;) b += s;
        for (size_t s; e > b && (s = detail::py_space_len_before(text, e)) != 0 && e - s >= b;) e -= s;
        detail::jtype root_type = detail::jtype::null;
        r.parsed = parse_answer(text.substr(b, e - b), b, &root_type);
        const answer_parse& a = r.parsed;
        if (!a.json_ok) {
            r.notes.push_back("the answer is not valid JSON (byte " + std::to_string(a.diagnostic.column) + ")");
        } else if (!a.is_list) {
            r.notes.push_back(std::string("the answer is ") + type_phrase(root_type) + ", not a list");
        } else {
            if (a.top_level_size == 0) r.notes.push_back("the answer list is empty");
            if (a.non_object_items > 0)
                r.notes.push_back(plural(a.non_object_items, a.non_object_items == 1 ? "answer item is" : "answer items are") +
                                  " not an object");
        }
    }
    return r;
}

}  // namespace aff
