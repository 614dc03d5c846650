// Tests of response.h: the block scanner and the answer reader.
// Expected values: the block rules written in response.h, read by hand off the six real Affordance-R1
// outputs in tests/fixtures/affordance-r1-outputs (hq-King/Affordance-R1 at d040e27; which
// closing tags each file lacks is listed in its README), and hand-built responses. A fixed-seed random
// test (test_util.h's PRNG, so wasm and native agree) checks the invariants on mixtures of tags, JSON
// fragments and bytes up to 1 MB.
#include "aff/response.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "check.h"
#include "test_util.h"

#ifndef AFF_FIXTURES_DIR
#error "AFF_FIXTURES_DIR must name tests/fixtures (set by tests/engine/CMakeLists.txt)"
#endif

using aff::block_state;
using aff::response;
using aff::text_block;

namespace {

std::string read_fixture(const char* name) {
    const std::string path = std::string(AFF_FIXTURES_DIR) + "/affordance-r1-outputs/" + name;
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        std::printf("  cannot read %s\n", path.c_str());
        return std::string();
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }
bool ends_with(std::string_view s, std::string_view p) { return s.size() >= p.size() && s.substr(s.size() - p.size()) == p; }

bool has_note(const response& r, std::string_view note) {
    for (const std::string& n : r.notes)
        if (n == note) return true;
    return false;
}

std::string all_notes(const response& r) {
    std::string s;
    for (const std::string& n : r.notes) s += "[" + n + "]";
    return s;
}

const char* const open_tags[3] = {"<think>", "<rethink>", "<answer>"};
const char* const close_tags[3] = {"</think>", "</rethink>", "</answer>"};

size_t count_of(std::string_view text, std::string_view what) {
    size_t n = 0;
    for (size_t p = text.find(what); p != std::string_view::npos; p = text.find(what, p + 1)) ++n;
    return n;
}

// The invariants of the block rules, checked by brute force (std::string_view::find). Returns "" when
// they hold, else what failed.
std::string violated(std::string_view text, const response& r) {
    const text_block* blocks[3] = {&r.think, &r.rethink, &r.answer};
    for (int k = 0; k < 3; ++k) {
        const text_block& b = *blocks[k];
        const std::string_view open = open_tags[k], close = close_tags[k];
        const size_t first = text.find(open);
        if (b.state == block_state::none) {
            if (first != std::string_view::npos) return std::string(open) + " present but state none";
            continue;
        }
        if (b.open != first) return std::string(open) + " is not the first occurrence";
        if (b.content_begin != b.open + open.size()) return "content_begin";
        if (!(b.content_begin <= b.content_end && b.content_end <= b.close_end && b.close_end <= text.size()))
            return "offsets out of order or bounds";
        if (size_t(b.repeats) + 1 != count_of(text, open)) return "repeats";
        const std::string_view content = b.content(text);
        for (const char* t : open_tags)
            if (content.find(t) != std::string_view::npos) return "an opening tag inside the content";
        if (content.find(close) != std::string_view::npos) return "its closing tag inside the content";
        if (b.state == block_state::complete) {
            if (text.substr(b.content_end, close.size()) != close) return "complete without its closing tag";
            if (b.close_end != b.content_end + close.size()) return "close_end";
        } else {
            if (b.close_end != b.content_end) return "truncated close_end";
            bool at_open = b.content_end == text.size();
            for (const char* t : open_tags) at_open = at_open || starts_with(text.substr(b.content_end), t);
            if (!at_open) return "truncated block not cut at an opening tag or the end";
        }
    }
    // Blocks never overlap.
    for (int a = 0; a < 3; ++a)
        for (int c = a + 1; c < 3; ++c) {
            const text_block &x = *blocks[a], &y = *blocks[c];
            if (x.state == block_state::none || y.state == block_state::none) continue;
            if (x.open < y.close_end && y.open < x.close_end) return "blocks overlap";
        }
    const aff::answer_parse& p = r.parsed;
    if (r.answer.state == block_state::none) {
        if (p.json_ok || !p.items.empty()) return "parsed without an answer";
        return "";
    }
    if (p.json_ok != (p.diagnostic.code == aff::errc::ok)) return "json_ok vs diagnostic";
    if (!p.json_ok) {
        if (p.diagnostic.code != aff::errc::parse_error) return "diagnostic code";
        if (p.diagnostic.column < int64_t(r.answer.content_begin) || p.diagnostic.column > int64_t(r.answer.content_end))
            return "diagnostic column outside the answer";
        if (!p.items.empty() || p.is_list) return "items without JSON";
    }
    size_t prev = 0;
    for (const aff::answer_item& it : p.items) {
        if (it.offset < r.answer.content_begin || it.offset >= r.answer.content_end) return "item offset outside";
        if (text[it.offset] != '{') return "item offset not at '{'";
        if (it.offset < prev) return "item offsets not increasing";
        prev = it.offset + 1;
        if (it.bbox_ok && !it.has_bbox) return "bbox_ok without has_bbox";
        if (it.point_ok && !it.has_point) return "point_ok without has_point";
        if (it.affordance_ok && !it.has_affordance) return "affordance_ok without has_affordance";
        if (!it.extra_json.empty() && (it.extra_json.front() != '{' || it.extra_json.back() != '}'))
            return "extra_json not an object";
    }
    if (p.is_list && p.items.size() + size_t(p.non_object_items) != p.top_level_size) return "list counts";
    if (p.json_ok && !p.is_list && p.non_object_items != 0) return "non_object_items outside a list";
    return "";
}

bool same(const response& a, const response& b) {
    auto eq = [](const text_block& x, const text_block& y) {
        return x.state == y.state && x.open == y.open && x.content_begin == y.content_begin &&
               x.content_end == y.content_end && x.close_end == y.close_end && x.repeats == y.repeats;
    };
    if (!eq(a.think, b.think) || !eq(a.rethink, b.rethink) || !eq(a.answer, b.answer)) return false;
    if (a.notes != b.notes || a.parsed.json_ok != b.parsed.json_ok || a.parsed.items.size() != b.parsed.items.size())
        return false;
    for (size_t k = 0; k < a.parsed.items.size(); ++k) {
        const aff::answer_item &x = a.parsed.items[k], &y = b.parsed.items[k];
        if (!(x.bbox == y.bbox) || !(x.point == y.point) || x.affordance != y.affordance || x.extra_json != y.extra_json ||
            x.offset != y.offset)
            return false;
    }
    return a.parsed.diagnostic.column == b.parsed.diagnostic.column && a.parsed.top_level_size == b.parsed.top_level_size;
}

void check_item(const aff::answer_item& it, aff::box b, aff::point p, const char* affordance) {
    CHECK(it.has_bbox && it.bbox_ok);
    CHECK(it.has_point && it.point_ok);
    CHECK(it.has_affordance && it.affordance_ok);
    CHECK_EQ(it.bbox, b);
    CHECK_EQ(it.point, p);
    CHECK_EQ(it.affordance, std::string(affordance));
    CHECK_EQ(it.extra_json, std::string());
}

// The answer of a fixture: complete, one well-formed item at the '{' right after "<answer>[".
void check_single_answer(const std::string& t, const response& r, aff::box b, aff::point p, const char* affordance) {
    CHECK(r.answer.state == block_state::complete);
    CHECK_EQ(r.answer.repeats, 0);
    CHECK(r.parsed.json_ok);
    CHECK(r.parsed.is_list);
    CHECK_EQ(r.parsed.top_level_size, size_t(1));
    CHECK_EQ(r.parsed.non_object_items, 0);
    REQUIRE(r.parsed.items.size() == 1);
    check_item(r.parsed.items[0], b, p, affordance);
    CHECK_EQ(r.parsed.items[0].offset, r.answer.content_begin + 1);
    CHECK_EQ(t.substr(r.parsed.items[0].offset, 12), std::string("{\"bbox_2d\": "));
    CHECK(ends_with(r.answer.content(t), "}]"));
}

}  // namespace

TEST(response_block_state_names) {
    CHECK_EQ(std::string(aff::block_state_name(block_state::none)), std::string("none"));
    CHECK_EQ(std::string(aff::block_state_name(block_state::truncated)), std::string("truncated"));
    CHECK_EQ(std::string(aff::block_state_name(block_state::complete)), std::string("complete"));
}

TEST(response_fixture_chair_complete_with_question_before) {
    const std::string t = read_fixture("chair.txt");
    REQUIRE(!t.empty());
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::complete);
    CHECK(r.rethink.state == block_state::complete);
    CHECK(starts_with(t.substr(r.think.open), "<think> The thinking process"));
    CHECK(starts_with(r.think.content(t), " The thinking process involves"));
    CHECK(ends_with(r.think.content(t), "matches the problem statement."));
    CHECK_EQ(t.substr(r.think.content_end, 8), std::string("</think>"));
    CHECK(starts_with(r.rethink.content(t), " The rethinking process"));
    CHECK(ends_with(r.rethink.content(t), "the correct part to focus on."));
    CHECK_EQ(r.answer.close_end, t.size());  // the file ends with </answer>
    check_single_answer(t, r, {330, 319, 760, 510}, {480, 400}, "sit");
    CHECK(has_note(r, "text before <think>"));
    CHECK(!has_note(r, "text after </answer>"));
    CHECK_EQ(r.notes.size(), size_t(1));
    CHECK(r.think.open > 0);
    CHECK(starts_with(t, "User question:"));
}

TEST(response_fixture_hammer_complete_with_question_after) {
    const std::string t = read_fixture("hammer.txt");
    REQUIRE(!t.empty());
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::complete);
    CHECK(r.rethink.state == block_state::complete);
    CHECK_EQ(r.think.open, size_t(0));
    CHECK_EQ(r.think.content_begin, size_t(7));
    CHECK(ends_with(r.think.content(t), "to use the hammer. "));
    CHECK(ends_with(r.rethink.content(t), "to use the hammer. "));
    check_single_answer(t, r, {0, 274, 522, 786}, {25, 746}, "hold");
    CHECK(has_note(r, "text after </answer>"));
    CHECK_EQ(r.notes.size(), size_t(1));
}

TEST(response_fixture_knife2_missing_think_and_rethink_closers) {
    const std::string t = read_fixture("knife2.txt");
    REQUIRE(!t.empty());
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::truncated);
    CHECK_EQ(r.think.open, size_t(0));
    CHECK_EQ(r.think.content_end, r.rethink.open);  // cut by <rethink>
    CHECK_EQ(r.think.close_end, r.think.content_end);
    CHECK(starts_with(r.think.content(t), "\nThe part of a knife"));
    CHECK(ends_with(r.think.content(t), "providing a secure grip.\n"));
    CHECK(r.rethink.state == block_state::truncated);
    CHECK_EQ(r.rethink.content_end, r.answer.open);  // cut by <answer>
    CHECK(ends_with(r.rethink.content(t), "allow for holding firmly\n"));
    check_single_answer(t, r, {415, 3, 755, 306}, {664, 66}, "hold");
    CHECK(has_note(r, "missing </think>"));
    CHECK(has_note(r, "missing </rethink>"));
    CHECK(has_note(r, "text after </answer>"));
    CHECK_EQ(r.notes.size(), size_t(3));
}

TEST(response_fixture_knife3_missing_think_closer) {
    const std::string t = read_fixture("knife3.txt");
    REQUIRE(!t.empty());
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::truncated);
    CHECK_EQ(r.think.content_end, r.rethink.open);
    CHECK(ends_with(r.think.content(t), "allows the user to hold\n\n"));
    CHECK(r.rethink.state == block_state::complete);
    CHECK_EQ(r.rethink.content(t), std::string_view("\nThe handle of the knife is the part that allows the user to hold\n"));
    CHECK_EQ(t.substr(r.rethink.close_end, 3), std::string(" \n\n"));  // "</rethink> " then a blank line
    CHECK_EQ(r.answer.open, r.rethink.close_end + 3);
    check_single_answer(t, r, {620, 19, 776, 199}, {731, 70}, "hold");
    CHECK(has_note(r, "missing </think>"));
    CHECK(has_note(r, "text after </answer>"));
    CHECK(!has_note(r, "missing </rethink>"));
    CHECK_EQ(r.notes.size(), size_t(2));
}

TEST(response_fixture_mug_missing_think_closer_question_before) {
    const std::string t = read_fixture("mug.txt");
    REQUIRE(!t.empty());
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::truncated);
    CHECK_EQ(r.think.content(t), std::string_view("\nThe question asks for the part of the mug that should be grasped to hold\n\n"));
    CHECK(r.rethink.state == block_state::complete);
    CHECK(ends_with(r.rethink.content(t), "would be grasped to hold\n\n"));
    check_single_answer(t, r, {570, 182, 810, 630}, {752, 314}, "grasp");
    CHECK_EQ(r.answer.close_end, t.size());
    CHECK(has_note(r, "missing </think>"));
    CHECK(has_note(r, "text before <think>"));
    CHECK_EQ(r.notes.size(), size_t(2));
}

TEST(response_fixture_mug1_missing_rethink_closer) {
    const std::string t = read_fixture("mug1.txt");
    REQUIRE(!t.empty());
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::complete);
    CHECK(ends_with(r.think.content(t), "typically used to hold the mug.\n"));
    CHECK(r.rethink.state == block_state::truncated);
    CHECK_EQ(r.rethink.content_end, r.answer.open);
    CHECK(ends_with(r.rethink.content(t), "The analysis should confirm\n\n"));
    check_single_answer(t, r, {482, 266, 701, 546}, {656, 404}, "grasp");
    CHECK(has_note(r, "missing </rethink>"));
    CHECK(has_note(r, "text before <think>"));
    CHECK_EQ(r.notes.size(), size_t(2));
}

TEST(response_fixtures_satisfy_invariants) {
    for (const char* name : {"chair.txt", "hammer.txt", "knife2.txt", "knife3.txt", "mug.txt", "mug1.txt"}) {
        const std::string t = read_fixture(name);
        const std::string why = violated(t, aff::response_parse(t));
        if (!why.empty()) std::printf("  %s: %s\n", name, why.c_str());
        CHECK(why.empty());
    }
}

TEST(response_empty_and_no_tags) {
    const response r = aff::response_parse("");
    CHECK(r.think.state == block_state::none);
    CHECK(r.rethink.state == block_state::none);
    CHECK(r.answer.state == block_state::none);
    CHECK(!r.parsed.json_ok);
    CHECK(r.parsed.items.empty());
    CHECK(has_note(r, "no <think> block"));
    CHECK(has_note(r, "no <rethink> block"));
    CHECK(has_note(r, "no <answer> block"));
    CHECK_EQ(r.notes.size(), size_t(3));
    CHECK(r.think.content("").empty());
    // Near misses are not tags.
    const std::string near = "<Think>a</Think> < think> <thinking> <think <rethink <answer <answe> </ answer> <think/> think>";
    const response n = aff::response_parse(near);
    CHECK(n.think.state == block_state::none);
    CHECK(n.rethink.state == block_state::none);
    CHECK(n.answer.state == block_state::none);
}

TEST(response_perfect_layout) {
    const std::string t = "<think>a</think>\n<rethink>b</rethink> <answer> [ ] </answer>";
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::complete);
    CHECK_EQ(r.think.open, size_t(0));
    CHECK_EQ(r.think.content_begin, size_t(7));
    CHECK_EQ(r.think.content_end, size_t(8));
    CHECK_EQ(r.think.close_end, size_t(16));
    CHECK_EQ(r.think.content(t), std::string_view("a"));
    CHECK(r.rethink.state == block_state::complete);
    CHECK_EQ(r.rethink.open, size_t(17));
    CHECK_EQ(r.rethink.content(t), std::string_view("b"));
    CHECK_EQ(r.rethink.close_end, size_t(37));
    CHECK(r.answer.state == block_state::complete);
    CHECK_EQ(r.answer.open, size_t(38));
    CHECK_EQ(r.answer.content(t), std::string_view(" [ ] "));
    CHECK(r.parsed.json_ok);
    CHECK(r.parsed.is_list);
    CHECK_EQ(r.parsed.top_level_size, size_t(0));
    CHECK(has_note(r, "the answer list is empty"));
    CHECK_EQ(r.notes.size(), size_t(1));
}

TEST(response_rethink_closer_does_not_close_think) {
    // "</rethink>" ends with "think>": it must not be taken for "</think>".
    const std::string t = "<think>a</rethink>b";
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::truncated);
    CHECK_EQ(r.think.content(t), std::string_view("a</rethink>b"));
    CHECK_EQ(r.think.content_end, t.size());
    CHECK(r.rethink.state == block_state::none);
    CHECK(has_note(r, "missing </think>"));
    CHECK(has_note(r, "stray </rethink>"));
    // And "<rethink>" does not open a think block.
    const response q = aff::response_parse("<rethink>x</rethink>");
    CHECK(q.think.state == block_state::none);
    CHECK(q.rethink.state == block_state::complete);
}

TEST(response_repeats_and_truncation_at_next_opening_tag) {
    const std::string t = "<think>a<think>b</think><answer>[1]</answer><answer>[2]</answer><answer>";
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::truncated);  // cut by the second <think>
    CHECK_EQ(r.think.content(t), std::string_view("a"));
    CHECK_EQ(r.think.repeats, 1);
    CHECK(r.answer.state == block_state::complete);
    CHECK_EQ(r.answer.content(t), std::string_view("[1]"));
    CHECK_EQ(r.answer.repeats, 2);
    CHECK_EQ(r.parsed.top_level_size, size_t(1));
    CHECK_EQ(r.parsed.non_object_items, 1);
    CHECK(has_note(r, "2 <think> blocks: the first is used"));
    CHECK(has_note(r, "3 <answer> blocks: the first is used"));
    CHECK(has_note(r, "missing </think>"));
    CHECK(has_note(r, "1 answer item is not an object"));
    CHECK(!has_note(r, "stray </think>"));   // the second <think>'s own closer
    CHECK(!has_note(r, "stray </answer>"));
    // A closing tag after the cut belongs to nobody.
    const std::string u = "<think>a<answer>[]</answer></think></think>";
    const response s = aff::response_parse(u);
    CHECK(s.think.state == block_state::truncated);
    CHECK_EQ(s.think.content(u), std::string_view("a"));
    CHECK(s.answer.state == block_state::complete);
    CHECK(has_note(s, "2 stray </think>"));
    CHECK(has_note(s, "text after </answer>"));
}

TEST(response_other_closers_inside_a_complete_block) {
    const std::string t = "<think>x </answer> y </rethink></think>";
    const response r = aff::response_parse(t);
    CHECK(r.think.state == block_state::complete);
    CHECK_EQ(r.think.content(t), std::string_view("x </answer> y </rethink>"));
    CHECK_EQ(r.think.close_end, t.size());
    CHECK(has_note(r, "stray </answer>"));
    CHECK(has_note(r, "stray </rethink>"));
}

TEST(response_layout_notes) {
    {
        const std::string t = "hi <think>a</think> so <rethink>b</rethink>\n\t <answer>[]</answer> bye";
        const response r = aff::response_parse(t);
        CHECK(has_note(r, "text before <think>"));
        CHECK(has_note(r, "text between </think> and <rethink>"));
        CHECK(!has_note(r, "text between </rethink> and <answer>"));
        CHECK(has_note(r, "text after </answer>"));
    }
    {
        const std::string t = "<answer>[]</answer><think>t</think>";
        const response r = aff::response_parse(t);
        CHECK(has_note(r, "blocks out of order: <answer> before <think>"));
        CHECK(has_note(r, "no <rethink> block"));
    }
    {
        // Python's \s is whitespace for these notes too (form feed, U+00A0, U+3000).
        const std::string t = "\f\xc2\xa0<think>a</think>\xe3\x80\x80<rethink>b</rethink><answer>[]</answer>\v";
        const response r = aff::response_parse(t);
        CHECK_EQ(all_notes(r), std::string("[the answer list is empty]"));
    }
    {
        const std::string t = "<think>a<rethink>b<answer>[";
        const response r = aff::response_parse(t);
        CHECK(r.answer.state == block_state::truncated);
        CHECK(!has_note(r, "text after the unclosed <answer> block"));
        CHECK(has_note(r, "missing </answer>"));
        CHECK(has_note(r, "the answer is not valid JSON (byte 27)"));
    }
    {
        const std::string t = "<think>a</think><think>b<rethink>c</rethink>";
        const response r = aff::response_parse(t);
        CHECK(has_note(r, "text between </think> and <rethink>"));  // "<think>b" is a repeat, not used
    }
}

TEST(response_answer_trimmed_like_python_regex) {
    // The reference takes r'<answer>\s*(.*?)\s*</answer>': Python's \s, wider than JSON whitespace.
    const std::string t = "<answer>\f\v \xc2\xa0[{\"bbox_2d\": [1, 2, 3, 4]}]\xe2\x80\xa8\r\n</answer>";
    const response r = aff::response_parse(t);
    CHECK(r.parsed.json_ok);
    REQUIRE(r.parsed.items.size() == 1);
    CHECK_EQ(r.parsed.items[0].offset, size_t(8 + 5 + 1));
    CHECK(r.parsed.items[0].bbox_ok);
    CHECK_EQ(r.parsed.items[0].bbox, (aff::box{1, 2, 3, 4}));
    CHECK(!r.parsed.items[0].has_point);
    // But only around it: a form feed inside the JSON is an error, at its byte offset in the text.
    const std::string u = "<answer> [1,\f2] </answer>";
    const response s = aff::response_parse(u);
    CHECK(!s.parsed.json_ok);
    CHECK_EQ(s.parsed.diagnostic.column, int64_t(12));
}

TEST(response_answer_json_errors) {
    const std::string t = "<think>a</think><rethink>b</rethink><answer>\n[{\"bbox_2d\": [1,2,3,4],}]\n</answer>";
    const response r = aff::response_parse(t);
    CHECK(r.answer.state == block_state::complete);
    CHECK(!r.parsed.json_ok);
    CHECK(!r.parsed.is_list);
    CHECK(r.parsed.items.empty());
    CHECK(r.parsed.diagnostic.code == aff::errc::parse_error);
    const size_t brace = t.find(",}") + 1;
    CHECK_EQ(r.parsed.diagnostic.column, int64_t(brace));
    CHECK(starts_with(r.parsed.diagnostic.message, "Expecting property name enclosed in double quotes"));
    CHECK(r.parsed.diagnostic.message.find("JSON list") != std::string::npos);  // says what to do
    CHECK(has_note(r, "the answer is not valid JSON (byte " + std::to_string(brace) + ")"));
    // Empty content, markdown fences, Python-style quotes.
    CHECK_EQ(aff::response_parse("<answer>  </answer>").parsed.diagnostic.column, int64_t(10));
    CHECK_EQ(aff::response_parse("<answer>```json\n[]\n```</answer>").parsed.diagnostic.column, int64_t(8));
    CHECK_EQ(aff::response_parse("<answer>[{'bbox_2d': [1,2,3,4]}]</answer>").parsed.diagnostic.column, int64_t(10));
    // Direct use with a base offset (EasyR1 solution strings).
    const aff::answer_parse a = aff::answer_parse_json("[1 2]", 100);
    CHECK(!a.json_ok);
    CHECK_EQ(a.diagnostic.column, int64_t(103));
    CHECK(starts_with(a.diagnostic.message, "Expecting ',' delimiter"));
}

TEST(response_answer_item_shapes) {
    const std::string t =
        R"(<answer>[{"bbox_2d": [1.5, 2, 3e1, -4], "point_2d": [5, 6.25], "affordance": "cut_with"},)"
        R"( {"bbox_2d": [1, 2, 3], "point_2d": [1, "2"], "affordance": 3},)"
        R"( {"bbox_2d": "1,2,3,4", "point_2d": [[1], 2], "affordance": null},)"
        R"( {"bbox_2d": [true, 2, 3, 4], "point_2d": {"x": 1, "y": 2}},)"
        R"( {"bbox_2d": [NaN, 2, 3, 99999999999999999999], "point_2d": [-Infinity, 0]},)"
        R"( {"bbox_2d": [0, 0, 0, 0], "bbox_2d": [9, 8, 7, 6], "affordance": "a", "affordance": "hold"},)"
        R"( {}, 7, "x", [], null])"
        R"(</answer>)";
    const response r = aff::response_parse(t);
    REQUIRE(r.parsed.json_ok);
    CHECK(r.parsed.is_list);
    CHECK_EQ(r.parsed.top_level_size, size_t(11));
    CHECK_EQ(r.parsed.non_object_items, 4);
    REQUIRE(r.parsed.items.size() == 7);
    const auto& it = r.parsed.items;
    check_item(it[0], {1.5, 2, 30, -4}, {5, 6.25}, "cut_with");
    CHECK(it[1].has_bbox && !it[1].bbox_ok);           // 3 numbers
    CHECK(it[1].has_point && !it[1].point_ok);         // a string element
    CHECK(it[1].has_affordance && !it[1].affordance_ok);
    CHECK_EQ(it[1].bbox, aff::box{});                  // left at zero when the shape is wrong
    CHECK(it[2].has_bbox && !it[2].bbox_ok);
    CHECK(it[2].has_point && !it[2].point_ok);
    CHECK(it[2].has_affordance && !it[2].affordance_ok);
    CHECK(it[3].has_bbox && !it[3].bbox_ok);           // true is not a number here
    CHECK(it[3].has_point && !it[3].point_ok);
    CHECK(!it[3].has_affordance);
    CHECK(it[4].bbox_ok);                              // NaN, big integers: numbers
    CHECK(std::isnan(it[4].bbox.x1));
    CHECK_EQ(it[4].bbox.y2, 1e20);
    CHECK(it[4].point_ok);
    CHECK(std::isinf(it[4].point.x));
    CHECK(it[5].bbox_ok);                              // duplicates: the last value wins
    CHECK_EQ(it[5].bbox, (aff::box{9, 8, 7, 6}));
    CHECK_EQ(it[5].affordance, std::string("hold"));
    CHECK(!it[5].has_point);
    CHECK(!it[6].has_bbox && !it[6].has_point && !it[6].has_affordance);
    // Offsets: each item's '{'.
    for (const aff::answer_item& x : it) CHECK_EQ(t[x.offset], '{');
    CHECK_EQ(it[0].offset, size_t(9));
    CHECK_EQ(it[6].offset, t.find("{}"));
}

TEST(response_answer_unknown_keys_kept_as_json) {
    const std::string t =
        "<answer>[{\"object_part\": \"handle\", \"bbox_2d\": [1,2,3,4], \"z\": {\"b\": [1.50, \"\\u00e9\", true]},"
        " \"affordance\": \"hold\", \"n\": null, \"z\": 0}]</answer>";
    const response r = aff::response_parse(t);
    REQUIRE(r.parsed.items.size() == 1);
    // Python dict order: first-seen keys, last values ("z" keeps its place, takes 0).
    CHECK_EQ(r.parsed.items[0].extra_json, std::string("{\"object_part\":\"handle\",\"z\":0,\"n\":null}"));
    const std::string u = "<answer>[{\"q\": {\"b\": [1.50, \"\\u00e9\", true, -0.0, 1E2]}}]</answer>";
    const response s = aff::response_parse(u);
    REQUIRE(s.parsed.items.size() == 1);
    CHECK_EQ(s.parsed.items[0].extra_json, std::string("{\"q\":{\"b\":[1.5,\"\xc3\xa9\",true,-0.0,100.0]}}"));
}

TEST(response_answer_not_a_list) {
    {
        const std::string t = "<answer>{\"bbox_2d\": [1,2,3,4], \"point_2d\": [2,3], \"extra\": 1, \"bbox_2d\": [5,6,7,8]}</answer>";
        const response r = aff::response_parse(t);
        CHECK(r.parsed.json_ok);
        CHECK(!r.parsed.is_list);
        CHECK_EQ(r.parsed.top_level_size, size_t(3));  // len(dict): distinct keys
        REQUIRE(r.parsed.items.size() == 1);
        CHECK_EQ(r.parsed.items[0].offset, size_t(8));
        CHECK_EQ(r.parsed.items[0].bbox, (aff::box{5, 6, 7, 8}));
        CHECK_EQ(r.parsed.items[0].extra_json, std::string("{\"extra\":1}"));
        CHECK(has_note(r, "the answer is an object, not a list"));
    }
    {
        // len(str) counts code points: "h\u00e9\U0001F600" is 3; a lone surrogate escape is one more.
        const response r = aff::response_parse("<answer>\"h\xc3\xa9\xf0\x9f\x98\x80\\ud800\"</answer>");
        CHECK(r.parsed.json_ok);
        CHECK(!r.parsed.is_list);
        CHECK_EQ(r.parsed.top_level_size, size_t(4));
        CHECK(r.parsed.items.empty());
        CHECK(has_note(r, "the answer is a string, not a list"));
    }
    {
        const response r = aff::response_parse("<answer>42</answer>");
        CHECK(r.parsed.json_ok);
        CHECK_EQ(r.parsed.top_level_size, size_t(0));
        CHECK(has_note(r, "the answer is an integer, not a list"));
    }
}

TEST(response_deep_nesting_gives_depth_diagnostic) {
    const std::string t = "<think>x</think><answer>" + std::string(1 << 20, '[');
    const auto t0 = std::chrono::steady_clock::now();
    const response r = aff::response_parse(t);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  1 MB of '[': %.2f ms\n", ms);
    CHECK(r.answer.state == block_state::truncated);
    CHECK(!r.parsed.json_ok);
    CHECK_EQ(r.parsed.diagnostic.column, int64_t(24 + 512));
    CHECK(r.parsed.diagnostic.message.find("Nesting too deep (more than 512") != std::string::npos);
    // 512 levels are fine.
    const std::string ok = "<answer>" + std::string(512, '[') + std::string(512, ']') + "</answer>";
    CHECK(aff::response_parse(ok).parsed.json_ok);
}

TEST(response_random_mixtures_up_to_1mb) {
    test_util::rng rng(20240611u);
    static const char* const pieces[] = {
        "<think>", "</think>", "<rethink>", "</rethink>", "<answer>", "</answer>",  // tags
        "<think", "</think", "<rethin", "</answe", "<", "</", ">", "think>", "rethink>", "answer>",  // near misses
        "[{\"bbox_2d\": [330,319,760,510], \"point_2d\": [480,400], \"affordance\": \"sit\"}]",
        "{\"bbox_2d\": [1,2,3,4]", "\"point_2d\": [5, 6]", "\"affordance\": \"hold\"", "{", "}", "[", "]", ",", ":",
        "\"", "\\", "\\u", "\\ud800", "NaN", "-Infinity", "1e400", "123456789012345678901234567890", "0.5", "-",
        " ", "\n", "\t", "\f", "\xc2\xa0", "\xe3\x80\x80", "The handle is the part. ", "\xc3\xa9", "\xff", "\x00",
    };
    const int n_pieces = int(sizeof pieces / sizeof pieces[0]);
    std::vector<std::string> cases;
    for (int c = 0; c < 400; ++c) {
        const int kind = rng.range(0, 99);
        const size_t target = kind < 70 ? size_t(rng.range(0, 2000)) : kind < 97 ? size_t(rng.range(0, 60000))
                                                                                  : size_t(rng.range(0, 1 << 18));
        std::string s;
        while (s.size() < target) {
            if (rng.chance(150)) {
                s.push_back(char(rng.range(0, 255)));  // a raw byte
            } else if (rng.chance(50)) {
                // A run of brackets (two statements: the order of argument evaluation is unspecified).
                const size_t run = size_t(rng.range(1, 600));
                s.append(run, rng.chance(500) ? '[' : '{');
            } else {
                s += pieces[rng.range(0, n_pieces - 1)];
            }
        }
        cases.push_back(std::move(s));
    }
    // Four 1 MB extremes: mixtures, one answer with many items, repeated tags, '<' everywhere.
    for (int k = 0; k < 2; ++k) {
        std::string s;
        while (s.size() < (1u << 20)) s += pieces[rng.range(0, n_pieces - 1)];
        cases.push_back(std::move(s));
    }
    {
        std::string s = "<think>t</think><rethink>r</rethink><answer>[";
        while (s.size() < (1u << 20)) s += "{\"bbox_2d\": [1,2,3,4], \"point_2d\": [2,3], \"affordance\": \"hold\", \"x\": [1]},";
        s += "{}]</answer>";
        cases.push_back(std::move(s));
    }
    {
        std::string s;
        while (s.size() < (1u << 20)) s += "<answer><think></think></answer><<<</";
        cases.push_back(std::move(s));
    }
    const auto t0 = std::chrono::steady_clock::now();
    size_t bytes = 0, items = 0, failures = 0;
    for (size_t c = 0; c < cases.size(); ++c) {
        const std::string& s = cases[c];
        bytes += s.size();
        const response r = aff::response_parse(s);
        items += r.parsed.items.size();
        const std::string why = violated(s, r);
        if (!why.empty() && ++failures <= 5) std::printf("  case %zu (%zu bytes): %s\n", c, s.size(), why.c_str());
        CHECK(why.empty());
        if (c % 37 == 0) CHECK(same(r, aff::response_parse(s)));  // no state kept between calls
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  %zu responses, %.1f MB, %zu items: %.1f ms\n", cases.size(), double(bytes) / (1 << 20), items, ms);
    CHECK(items > 10000);  // the generator does reach well-formed answers
}

AFF_TEST_MAIN()
