// libFuzzer target for the response parser (response.h) and the JSON parser under it (json_lite.h).
// Built and run by tools/fuzz.sh (clang++ -fsanitize=fuzzer,address,undefined); see README.md here.
//
// Besides crashes and sanitizer reports, it aborts when an invariant of the block rules or of the JSON
// reader does not hold, checked by brute force:
//  - each block opens at the FIRST occurrence of its tag, repeats = occurrences - 1, offsets ordered and
//    in bounds, contents hold no opening tag and not their own closing tag, a complete block ends with
//    its closing tag, a truncated one is cut at an opening tag or the end; blocks do not overlap;
//  - answer items lie inside the answer, at a '{', in order; list counts add up; errors carry a column
//    inside the answer;
//  - json_lite: a successful parse dumps to JSON that parses again and dumps to the same text (unless
//    the input holds raw surrogate bytes, which no Python str decoded from UTF-8 can: two adjacent raw
//    ones dump as an escaped pair, which JSON reads as one character); the whole input parsed as JSON
//    agrees with answer_parse_json on validity.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "aff/response.h"
#include "json_lite.h"

namespace {

[[noreturn]] void fail(const char* what) {
    std::fprintf(stderr, "invariant violated: %s\n", what);
    std::abort();
}

#define FUZZ_CHECK(cond) \
    do {                 \
        if (!(cond)) fail(#cond); \
    } while (0)

const char* const open_tags[3] = {"<think>", "<rethink>", "<answer>"};
const char* const close_tags[3] = {"</think>", "</rethink>", "</answer>"};

size_t count_of(std::string_view text, std::string_view what) {
    size_t n = 0;
    for (size_t p = text.find(what); p != std::string_view::npos; p = text.find(what, p + 1)) ++n;
    return n;
}

void check_block(std::string_view text, const aff::text_block& b, int k) {
    const std::string_view open = open_tags[k], close = close_tags[k];
    const size_t first = text.find(open);
    if (b.state == aff::block_state::none) {
        FUZZ_CHECK(first == std::string_view::npos);
        return;
    }
    FUZZ_CHECK(b.open == first);
    FUZZ_CHECK(b.content_begin == b.open + open.size());
    FUZZ_CHECK(b.content_begin <= b.content_end && b.content_end <= b.close_end && b.close_end <= text.size());
    FUZZ_CHECK(size_t(b.repeats) + 1 == count_of(text, open));
    const std::string_view content = b.content(text);
    for (const char* t : open_tags) FUZZ_CHECK(content.find(t) == std::string_view::npos);
    FUZZ_CHECK(content.find(close) == std::string_view::npos);
    if (b.state == aff::block_state::complete) {
        FUZZ_CHECK(text.substr(b.content_end, close.size()) == close);
        FUZZ_CHECK(b.close_end == b.content_end + close.size());
    } else {
        FUZZ_CHECK(b.close_end == b.content_end);
        bool at_open = b.content_end == text.size();
        for (const char* t : open_tags) at_open = at_open || text.substr(b.content_end).substr(0, std::strlen(t)) == t;
        FUZZ_CHECK(at_open);
    }
}

void check_parse(std::string_view text, const aff::answer_parse& p, size_t begin, size_t end) {
    FUZZ_CHECK(p.json_ok == (p.diagnostic.code == aff::errc::ok));
    if (!p.json_ok) {
        FUZZ_CHECK(p.diagnostic.code == aff::errc::parse_error);
        FUZZ_CHECK(p.diagnostic.column >= int64_t(begin) && p.diagnostic.column <= int64_t(end));
        FUZZ_CHECK(!p.diagnostic.message.empty());
        FUZZ_CHECK(p.items.empty() && !p.is_list && p.non_object_items == 0);
        return;
    }
    size_t prev = 0;
    for (const aff::answer_item& it : p.items) {
        FUZZ_CHECK(it.offset >= begin && it.offset < end);
        FUZZ_CHECK(text[it.offset] == '{');
        FUZZ_CHECK(it.offset >= prev);
        prev = it.offset + 1;
        FUZZ_CHECK(!it.bbox_ok || it.has_bbox);
        FUZZ_CHECK(!it.point_ok || it.has_point);
        FUZZ_CHECK(!it.affordance_ok || it.has_affordance);
        FUZZ_CHECK(it.extra_json.empty() || (it.extra_json.front() == '{' && it.extra_json.back() == '}'));
    }
    if (p.is_list) FUZZ_CHECK(p.items.size() + size_t(p.non_object_items) == p.top_level_size);
    else FUZZ_CHECK(p.non_object_items == 0 && p.items.size() <= 1);
}

// Raw WTF-8 surrogate bytes (ED A0..BF): invalid UTF-8.
bool has_raw_surrogate(std::string_view s) {
    for (size_t k = 0; k + 1 < s.size(); ++k)
        if (uint8_t(s[k]) == 0xED && (uint8_t(s[k + 1]) & 0xE0) == 0xA0) return true;
    return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);

    const aff::response r = aff::response_parse(text);
    const aff::text_block* blocks[3] = {&r.think, &r.rethink, &r.answer};
    for (int k = 0; k < 3; ++k) check_block(text, *blocks[k], k);
    for (int a = 0; a < 3; ++a)
        for (int c = a + 1; c < 3; ++c) {
            const aff::text_block &x = *blocks[a], &y = *blocks[c];
            if (x.state == aff::block_state::none || y.state == aff::block_state::none) continue;
            FUZZ_CHECK(!(x.open < y.close_end && y.open < x.close_end));
        }
    if (r.answer.state == aff::block_state::none) {
        FUZZ_CHECK(!r.parsed.json_ok && r.parsed.items.empty());
    } else {
        check_parse(text, r.parsed, r.answer.content_begin, r.answer.content_end);
    }
    FUZZ_CHECK(!r.notes.empty() || (r.think.state == aff::block_state::complete &&
                                    r.rethink.state == aff::block_state::complete &&
                                    r.answer.state == aff::block_state::complete));

    // The whole input as an answer / solution string.
    const aff::answer_parse whole = aff::answer_parse_json(text, 7);
    check_parse(std::string(7, ' ') + std::string(text), whole, 7, 7 + size);

    // json_lite directly: validity agrees, dumps round-trip.
    aff::detail::json_doc doc;
    const bool ok = aff::detail::json_lite_parse(text, doc);
    FUZZ_CHECK(ok == whole.json_ok);
    if (ok) {
        FUZZ_CHECK(doc.error_message.empty());
        const std::string once = aff::detail::json_lite_dump(doc, doc.root());
        aff::detail::json_doc again;
        FUZZ_CHECK(aff::detail::json_lite_parse(once, again));
        if (!has_raw_surrogate(text)) FUZZ_CHECK(aff::detail::json_lite_dump(again, again.root()) == once);
        FUZZ_CHECK(again.root().type == doc.root().type && again.root().count == doc.root().count);
    } else {
        FUZZ_CHECK(doc.error_offset <= size);
        FUZZ_CHECK(!doc.error_message.empty());
    }
    return 0;
}
