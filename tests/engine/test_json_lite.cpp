// Tests of json_lite.h: the strict JSON parser that must accept exactly what Python's json.loads
// accepts (CPython's C scanner, strict mode; ref: docs/reference/affordance-r1.md section 4, the
// reward parses answers with json.loads). Expected values come from the JSON grammar (RFC 8259), the
// documented json.loads behaviour (NaN/Infinity literals, dict semantics for duplicate keys, "Extra
// data", int/float split, the 4300-digit int limit) and hand-computed UTF-8 / byte offsets.
#include "json_lite.h"

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "check.h"

using aff::detail::jnode;
using aff::detail::json_doc;
using aff::detail::json_lite_dump;
using aff::detail::json_lite_parse;
using aff::detail::json_options;
using aff::detail::jtype;

namespace {

// Parses and returns ok; the doc is shared so storage reuse is exercised across cases.
json_doc& shared_doc() {
    static json_doc d;
    return d;
}

bool parses(std::string_view text, const json_options& opt = {}) { return json_lite_parse(text, shared_doc(), opt); }

// The error offset of a text that must fail (SIZE_MAX when it parsed).
size_t error_at(std::string_view text, const json_options& opt = {}) {
    json_doc& d = shared_doc();
    if (json_lite_parse(text, d, opt)) return size_t(-1);
    return d.error_offset;
}

std::string error_message(std::string_view text) {
    json_doc& d = shared_doc();
    return json_lite_parse(text, d) ? std::string("<parsed>") : d.error_message;
}

bool starts_with(const std::string& s, std::string_view prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

// Dump of the root of a text that must parse ("<error>" otherwise).
std::string dump(std::string_view text) {
    json_doc& d = shared_doc();
    if (!json_lite_parse(text, d)) return "<error>";
    return json_lite_dump(d, d.root());
}

std::vector<const jnode*> children(const json_doc& d, const jnode& n) {
    std::vector<const jnode*> v;
    d.for_each(n, [&](const jnode& c) { v.push_back(&c); });
    return v;
}

}  // namespace

TEST(json_scalars_and_types) {
    json_doc d;
    REQUIRE(json_lite_parse("null", d));
    CHECK(d.root().type == jtype::null);
    REQUIRE(json_lite_parse("true", d));
    CHECK(d.root().type == jtype::boolean);
    CHECK(d.root().b);
    REQUIRE(json_lite_parse("false", d));
    CHECK(d.root().type == jtype::boolean);
    CHECK(!d.root().b);
    REQUIRE(json_lite_parse("\"hi\"", d));
    CHECK(d.root().type == jtype::string);
    CHECK_EQ(d.str(d.root()), std::string_view("hi"));
    // Literal prefixes / case variants are not values.
    CHECK_EQ(error_at("nul"), size_t(0));
    CHECK_EQ(error_at("tru"), size_t(0));
    CHECK_EQ(error_at("True"), size_t(0));
    CHECK_EQ(error_at("None"), size_t(0));
    CHECK_EQ(error_at("nulls"), size_t(4));  // null, then extra data
}

TEST(json_integers_vs_floats) {
    json_doc d;
    // Python: int unless the literal has '.', 'e' or 'E'.
    REQUIRE(json_lite_parse("42", d));
    CHECK(d.root().type == jtype::integer);
    CHECK_EQ(d.root().i, int64_t(42));
    CHECK_EQ(d.root().d, 42.0);
    REQUIRE(json_lite_parse("-0", d));
    CHECK(d.root().type == jtype::integer);
    CHECK_EQ(d.root().i, int64_t(0));
    REQUIRE(json_lite_parse("1e5", d));
    CHECK(d.root().type == jtype::number);
    CHECK_EQ(d.root().d, 100000.0);
    REQUIRE(json_lite_parse("1E+2", d));
    CHECK(d.root().type == jtype::number);
    CHECK_EQ(d.root().d, 100.0);
    REQUIRE(json_lite_parse("2.0", d));
    CHECK(d.root().type == jtype::number);
    REQUIRE(json_lite_parse("1.5e3", d));
    CHECK_EQ(d.root().d, 1500.0);
    REQUIRE(json_lite_parse("-0.0", d));
    CHECK(d.root().type == jtype::number);
    CHECK(std::signbit(d.root().d));
    REQUIRE(json_lite_parse("0.1", d));
    CHECK_EQ(d.root().d, 0.1);
    REQUIRE(json_lite_parse("123.456e-7", d));
    CHECK_EQ(d.root().d, 123.456e-7);
    // float() of an out-of-range literal: inf / 0 (Python accepts both).
    REQUIRE(json_lite_parse("1e400", d));
    CHECK(std::isinf(d.root().d) && d.root().d > 0);
    REQUIRE(json_lite_parse("-1e400", d));
    CHECK(std::isinf(d.root().d) && d.root().d < 0);
    REQUIRE(json_lite_parse("1e-400", d));
    CHECK_EQ(d.root().d, 0.0);
    REQUIRE(json_lite_parse("0.000000000000000000000000000000000000000000000000001e-300", d));
    CHECK_EQ(d.root().d, 0.0);
    REQUIRE(json_lite_parse("4.9406564584124654e-324", d));  // the smallest subnormal
    CHECK(d.root().d > 0 && d.root().d < 1e-323);
}

TEST(json_int64_edges_and_big_integers) {
    json_doc d;
    REQUIRE(json_lite_parse("9223372036854775807", d));
    CHECK(!d.root().big);
    CHECK_EQ(d.root().i, INT64_MAX);
    REQUIRE(json_lite_parse("-9223372036854775808", d));
    CHECK(!d.root().big);
    CHECK_EQ(d.root().i, INT64_MIN);
    REQUIRE(json_lite_parse("9223372036854775808", d));  // 2^63
    CHECK(d.root().type == jtype::integer);
    CHECK(d.root().big);
    CHECK_EQ(d.root().d, 9223372036854775808.0);
    CHECK_EQ(d.str(d.root()), std::string_view("9223372036854775808"));
    REQUIRE(json_lite_parse("-9223372036854775809", d));
    CHECK(d.root().big);
    CHECK_EQ(d.str(d.root()), std::string_view("-9223372036854775809"));
    REQUIRE(json_lite_parse("18446744073709551616", d));  // 2^64: past uint64 too
    CHECK(d.root().big);
    CHECK_EQ(d.root().d, 18446744073709551616.0);
    REQUIRE(json_lite_parse("[123456789012345678901234567890]", d));
    CHECK(d.nodes[1].big);
    CHECK_NEAR(d.nodes[1].d, 1.2345678901234568e29, 1e14);
    // Verbatim in dumps (Python prints the int exactly).
    CHECK_EQ(dump("[123456789012345678901234567890,-99999999999999999999]"),
             std::string("[123456789012345678901234567890,-99999999999999999999]"));
    // Python's int() refuses more than 4300 digits (sign not counted); floats have no such limit.
    const std::string d4300(4300, '7'), d4301(4301, '7');
    CHECK(parses(d4300));
    CHECK(parses("-" + d4300));
    CHECK_EQ(error_at(d4301), size_t(0));
    CHECK_EQ(error_at("[1, -" + d4301 + "]"), size_t(4));
    CHECK(starts_with(error_message(d4301), "Exceeds the limit (4300 digits)"));
    CHECK(parses(d4301 + ".5"));
    json_options unlimited;
    unlimited.max_int_digits = 0;
    CHECK(parses(d4301, unlimited));
}

TEST(json_number_grammar_longest_prefix) {
    // -?(0|[1-9]\d*)(\.\d+)?([eE][-+]?\d+)?, longest prefix, then the structure decides.
    CHECK_EQ(error_at("01"), size_t(1));     // 0, then "Extra data"
    CHECK(starts_with(error_message("01"), "Extra data"));
    CHECK_EQ(error_at("[01]"), size_t(2));   // 0, then "Expecting ',' delimiter"
    CHECK(starts_with(error_message("[01]"), "Expecting ',' delimiter"));
    CHECK_EQ(error_at("1."), size_t(1));
    CHECK_EQ(error_at("1.e5"), size_t(1));
    CHECK_EQ(error_at("1e"), size_t(1));
    CHECK_EQ(error_at("1E+"), size_t(1));
    CHECK_EQ(error_at("0x10"), size_t(1));
    CHECK_EQ(error_at(".5"), size_t(0));
    CHECK(starts_with(error_message(".5"), "Expecting value"));
    CHECK_EQ(error_at("+1"), size_t(0));
    CHECK_EQ(error_at("-"), size_t(0));
    CHECK_EQ(error_at("--1"), size_t(0));
    CHECK_EQ(error_at("-a"), size_t(0));
    CHECK_EQ(error_at("[1.5.2]"), size_t(4));
}

TEST(json_python_literals) {
    json_doc d;
    REQUIRE(json_lite_parse("[NaN, Infinity, -Infinity]", d));
    const auto v = children(d, d.root());
    REQUIRE(v.size() == 3);
    CHECK(v[0]->type == jtype::number && std::isnan(v[0]->d));
    CHECK(v[1]->type == jtype::number && std::isinf(v[1]->d) && v[1]->d > 0);
    CHECK(v[2]->type == jtype::number && std::isinf(v[2]->d) && v[2]->d < 0);
    CHECK_EQ(dump("[NaN,Infinity,-Infinity]"), std::string("[NaN,Infinity,-Infinity]"));
    // Only these spellings.
    CHECK_EQ(error_at("-NaN"), size_t(0));
    CHECK_EQ(error_at("nan"), size_t(0));
    CHECK_EQ(error_at("inf"), size_t(0));
    CHECK_EQ(error_at("-Inf"), size_t(0));
    CHECK_EQ(error_at("[Infinit]"), size_t(1));
    CHECK_EQ(error_at("NaNa"), size_t(3));
    // Off: strict RFC 8259.
    json_options strict;
    strict.python_literals = false;
    CHECK_EQ(error_at("NaN", strict), size_t(0));
    CHECK_EQ(error_at("[1, Infinity]", strict), size_t(4));
    CHECK_EQ(error_at("-Infinity", strict), size_t(0));
    CHECK(parses("[1, 2.5]", strict));
}

TEST(json_whitespace_is_only_space_tab_cr_lf) {
    CHECK(parses(" \t\r\n[ \t\r\n1 \t\r\n, \t\r\n2 \t\r\n] \t\r\n"));
    CHECK(parses("{ \"a\" \n:\t1 }"));
    CHECK_EQ(error_at("\f1"), size_t(0));    // form feed is not JSON whitespace
    CHECK_EQ(error_at("\v1"), size_t(0));
    CHECK_EQ(error_at("1\f"), size_t(1));
    CHECK_EQ(error_at("[1,\f2]"), size_t(3));
    CHECK_EQ(error_at("\xc2\xa0" "1"), size_t(0));  // U+00A0
    CHECK_EQ(error_at(""), size_t(0));
    CHECK_EQ(error_at("   "), size_t(3));   // "Expecting value" after the whitespace
}

TEST(json_extra_data) {
    CHECK_EQ(error_at("1 2"), size_t(2));
    CHECK(starts_with(error_message("1 2"), "Extra data"));
    CHECK_EQ(error_at("[1]x"), size_t(3));
    CHECK_EQ(error_at("{} {}"), size_t(3));
    CHECK_EQ(error_at("[1] ]"), size_t(4));
    CHECK_EQ(error_at("\"a\"\"b\""), size_t(3));
    CHECK(parses("[1] \n"));
    CHECK_EQ(error_at(std::string_view("1\0", 2)), size_t(1));
}

TEST(json_string_escapes_to_utf8) {
    json_doc d;
    REQUIRE(json_lite_parse(R"("\"\\\/\b\f\n\r\t")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("\"\\/\b\f\n\r\t"));
    REQUIRE(json_lite_parse(R"("\u0041\u00e9\u20AC\u0000")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("A\xc3\xa9\xe2\x82\xac\0", 7));
    // A surrogate pair is one code point, U+1F600 = F0 9F 98 80.
    REQUIRE(json_lite_parse(R"("\ud83d\ude00")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("\xf0\x9f\x98\x80"));
    REQUIRE(json_lite_parse(R"("\uDBFF\uDFFF")", d));  // U+10FFFF
    CHECK_EQ(d.str(d.root()), std::string_view("\xf4\x8f\xbf\xbf"));
    // Raw UTF-8 passes through; DEL (0x7F) is not a control character for json.loads.
    REQUIRE(json_lite_parse("\"caf\xc3\xa9 \x7f \xe6\x97\xa5\"", d));
    CHECK_EQ(d.str(d.root()), std::string_view("caf\xc3\xa9 \x7f \xe6\x97\xa5"));
    REQUIRE(json_lite_parse("\"\"", d));
    CHECK_EQ(d.root().str_len, uint32_t(0));
}

TEST(json_lone_surrogates_are_wtf8) {
    json_doc d;
    // U+D800 -> ED A0 80, U+DC00 -> ED B0 80 (the 3-byte form, as Python keeps lone surrogates).
    REQUIRE(json_lite_parse(R"("\ud800")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("\xed\xa0\x80"));
    REQUIRE(json_lite_parse(R"("\udc00")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("\xed\xb0\x80"));
    // High followed by a non-low escape: both kept separately.
    REQUIRE(json_lite_parse(R"("\ud800\u0041")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("\xed\xa0\x80" "A"));
    // Low then high: not a pair.
    REQUIRE(json_lite_parse(R"("\udc00\ud800")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("\xed\xb0\x80\xed\xa0\x80"));
    // High then high then low: the second high pairs with the low.
    REQUIRE(json_lite_parse(R"("\ud800\ud83d\ude00")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("\xed\xa0\x80\xf0\x9f\x98\x80"));
    // High followed by a raw character.
    REQUIRE(json_lite_parse(R"("\ud800x")", d));
    CHECK_EQ(d.str(d.root()), std::string_view("\xed\xa0\x80x"));
    // Dumps escape them back, so the output stays valid UTF-8.
    CHECK_EQ(dump(R"(["\ud800","\uDC00x"])"), std::string(R"(["\ud800","\udc00x"])"));
}

TEST(json_string_errors_and_offsets) {
    // Raw control characters (< 0x20) are rejected where they are (strict mode).
    CHECK_EQ(error_at("\"a\nb\""), size_t(2));
    CHECK(starts_with(error_message("\"a\nb\""), "Invalid control character"));
    CHECK_EQ(error_at("\"\t\""), size_t(1));
    CHECK_EQ(error_at(std::string_view("[\"x\0\"]", 6)), size_t(3));
    CHECK_EQ(error_at("\"\x1f\""), size_t(1));
    CHECK_EQ(error_at("\"\r\""), size_t(1));
    // Unterminated: the offset of the opening quote.
    CHECK_EQ(error_at("\"abc"), size_t(0));
    CHECK(starts_with(error_message("\"abc"), "Unterminated string"));
    CHECK_EQ(error_at("[1, \"abc"), size_t(4));
    CHECK_EQ(error_at("\"abc\\"), size_t(0));
    CHECK_EQ(error_at("\"abc\\\""), size_t(0));
    // Bad escapes: the backslash; bad \u: the 'u'.
    CHECK_EQ(error_at(R"("\x")"), size_t(1));
    CHECK(starts_with(error_message(R"("\x")"), "Invalid \\escape"));
    CHECK_EQ(error_at(R"("\U0041")"), size_t(1));
    CHECK_EQ(error_at(R"("\'")"), size_t(1));
    CHECK_EQ(error_at(R"("ab\u12G4")"), size_t(4));
    CHECK(starts_with(error_message(R"("\u12G4")"), "Invalid \\uXXXX escape"));
    CHECK_EQ(error_at(R"("\u004")"), size_t(2));
    CHECK_EQ(error_at(R"("\u+041")"), size_t(2));
    CHECK_EQ(error_at(R"("\ud800\uZZZZ")"), size_t(8));  // a broken second half is an error too
    // An escape that ends the text is an invalid escape, not an unterminated string (as CPython).
    CHECK_EQ(error_at(R"("\u00e9)"), size_t(2));
    CHECK_EQ(error_at(R"("\ud83d\ude00)"), size_t(8));
}

TEST(json_structure_errors_match_python_positions) {
    CHECK_EQ(error_at("[1 2]"), size_t(3));
    CHECK(starts_with(error_message("[1 2]"), "Expecting ',' delimiter"));
    CHECK_EQ(error_at("[1,]"), size_t(3));  // trailing comma
    CHECK(starts_with(error_message("[1,]"), "Expecting value"));
    CHECK_EQ(error_at("[,1]"), size_t(1));
    CHECK_EQ(error_at("["), size_t(1));
    CHECK_EQ(error_at("[1"), size_t(2));
    CHECK_EQ(error_at("]"), size_t(0));
    CHECK_EQ(error_at("{\"a\" 1}"), size_t(5));
    CHECK(starts_with(error_message("{\"a\" 1}"), "Expecting ':' delimiter"));
    CHECK_EQ(error_at("{\"a\":1,}"), size_t(7));
    CHECK(starts_with(error_message("{\"a\":1,}"), "Expecting property name enclosed in double quotes"));
    CHECK_EQ(error_at("{1:2}"), size_t(1));
    CHECK_EQ(error_at("{'a':1}"), size_t(1));
    CHECK_EQ(error_at("{\"a\":1"), size_t(6));
    CHECK_EQ(error_at("{\"a\":}"), size_t(5));
    CHECK_EQ(error_at("{"), size_t(1));
    CHECK_EQ(error_at("{\"a\":1 \"b\":2}"), size_t(7));
    CHECK_EQ(error_at("[}"), size_t(1));
    CHECK_EQ(error_at("{]"), size_t(1));
    // Offsets are bytes: "é" is 2 bytes, so the 'x' is at byte 7 (Python says char 6).
    CHECK_EQ(error_at("[\"\xc3\xa9\", x]"), size_t(7));
}

TEST(json_dom_layout_counts_offsets) {
    json_doc d;
    const std::string_view t = R"( [ {"bbox_2d": [330,319,760,510], "point_2d": [480,400], "affordance": "sit"}, [], {}, 7 ])";
    REQUIRE(json_lite_parse(t, d));
    const jnode& root = d.root();
    CHECK(root.type == jtype::array);
    CHECK_EQ(root.count, uint32_t(4));
    CHECK_EQ(root.offset, uint32_t(1));
    const auto top = children(d, root);
    REQUIRE(top.size() == 4);
    CHECK(top[0]->type == jtype::object);
    CHECK_EQ(top[0]->count, uint32_t(3));
    CHECK_EQ(top[0]->offset, uint32_t(3));
    CHECK(top[1]->type == jtype::array);
    CHECK_EQ(top[1]->count, uint32_t(0));
    CHECK_EQ(top[1]->first_child, uint32_t(0));
    CHECK(top[2]->type == jtype::object);
    CHECK_EQ(top[2]->count, uint32_t(0));
    CHECK(top[3]->type == jtype::integer);
    CHECK_EQ(top[3]->i, int64_t(7));
    CHECK_EQ(t.substr(top[3]->offset, 1), std::string_view("7"));
    const jnode* bbox = d.find(*top[0], "bbox_2d");
    REQUIRE(bbox != nullptr);
    CHECK_EQ(t.substr(bbox->offset, 5), std::string_view("[330,"));
    CHECK_EQ(d.key(*bbox), std::string_view("bbox_2d"));
    const auto coords = children(d, *bbox);
    REQUIRE(coords.size() == 4);
    CHECK_EQ(coords[0]->i, int64_t(330));
    CHECK_EQ(coords[3]->i, int64_t(510));
    CHECK_EQ(t.substr(coords[2]->offset, 3), std::string_view("760"));
    const jnode* aff = d.find(*top[0], "affordance");
    REQUIRE(aff != nullptr);
    CHECK_EQ(d.str(*aff), std::string_view("sit"));
    CHECK(d.find(*top[0], "missing") == nullptr);
    CHECK(d.find(root, "bbox_2d") == nullptr);  // not an object
    // Keys with escapes are decoded before lookup.
    REQUIRE(json_lite_parse(R"({"b\u0062ox": 1})", d));
    CHECK(d.find(d.root(), "bbox") != nullptr);
}

TEST(json_duplicate_keys_python_dict_semantics) {
    json_doc d;
    REQUIRE(json_lite_parse(R"({"a": 1, "b": 2, "a": 3})", d));
    CHECK_EQ(d.root().count, uint32_t(2));
    const auto m = children(d, d.root());
    REQUIRE(m.size() == 2);
    CHECK_EQ(d.key(*m[0]), std::string_view("a"));  // first-seen position ...
    CHECK_EQ(m[0]->i, int64_t(3));                  // ... last value
    CHECK_EQ(d.key(*m[1]), std::string_view("b"));
    CHECK_EQ(d.find(d.root(), "a")->i, int64_t(3));
    CHECK_EQ(dump(R"({"a": 1, "b": 2, "a": 3})"), std::string(R"({"a":3,"b":2})"));
    // Three copies, container values, and a key spelled with an escape.
    CHECK_EQ(dump(R"({"x":[1],"y":0,"x":{"k":1},"\u0078":"last","y":null})"), std::string(R"({"x":"last","y":null})"));
    // Nested objects dedupe independently.
    CHECK_EQ(dump(R"([{"a":1,"a":2},{"a":{"b":1,"b":2},"c":0}])"), std::string(R"([{"a":2},{"a":{"b":2},"c":0}])"));
    // A large object (the sorting path): keys k0..k29, then k0..k29 again with new values, then k5.
    std::string big = "{";
    for (int r = 0; r < 2; ++r)
        for (int k = 0; k < 30; ++k) {
            big += "\"k";
            big += std::to_string(k);
            big += "\":";
            big += std::to_string(r * 100 + k);
            big += ",";
        }
    big += "\"k5\":-1}";
    REQUIRE(json_lite_parse(big, d));
    CHECK_EQ(d.root().count, uint32_t(30));
    const auto bm = children(d, d.root());
    REQUIRE(bm.size() == 30);
    for (int k = 0; k < 30; ++k) {
        std::string key = "k";
        key += std::to_string(k);
        CHECK_EQ(std::string(d.key(*bm[size_t(k)])), key);
        CHECK_EQ(bm[size_t(k)]->i, int64_t(k == 5 ? -1 : 100 + k));
    }
    // Distinct keys that share prefixes are not duplicates.
    REQUIRE(json_lite_parse(R"({"a":1,"ab":2,"":3,"a ":4})", d));
    CHECK_EQ(d.root().count, uint32_t(4));
}

TEST(json_depth_limit) {
    const std::string ok512 = std::string(512, '[') + std::string(512, ']');
    const std::string bad513 = std::string(513, '[') + std::string(513, ']');
    CHECK(parses(ok512));
    CHECK_EQ(error_at(bad513), size_t(512));
    CHECK(starts_with(error_message(bad513), "Nesting too deep (more than 512"));
    std::string objs;
    for (int k = 0; k < 513; ++k) objs += "{\"a\":";
    objs += "1" + std::string(513, '}');
    CHECK_EQ(error_at(objs), size_t(512 * 5));
    // 1 MB of '[' fails fast at the limit, with no stack use.
    const std::string deep(1 << 20, '[');
    CHECK_EQ(error_at(deep), size_t(512));
    json_options shallow;
    shallow.max_depth = 2;
    CHECK(parses("[[1]]", shallow));
    CHECK_EQ(error_at("[[[1]]]", shallow), size_t(2));
    CHECK_EQ(error_at("{\"a\":[{}]}", shallow), size_t(6));
    // Depth counts open containers, not total containers.
    std::string wide = "[";
    for (int k = 0; k < 2000; ++k) wide += "[[]],";
    wide += "1]";
    CHECK(parses(wide, shallow) == false);  // [[ ]] inside [ is depth 3
    json_options three;
    three.max_depth = 3;
    CHECK(parses(wide, three));
}

TEST(json_dump_python_style) {
    // Compact separators, Python repr() for floats.
    CHECK_EQ(dump(R"( { "a" : [ 1 , 2.0 , true , null , "s" ] , "b" : { } , "c" : [ ] } )"),
             std::string(R"({"a":[1,2.0,true,null,"s"],"b":{},"c":[]})"));
    CHECK_EQ(dump("1e16"), std::string("1e+16"));
    CHECK_EQ(dump("1e15"), std::string("1000000000000000.0"));
    CHECK_EQ(dump("123456789012345678.0"), std::string("1.2345678901234568e+17"));
    CHECK_EQ(dump("0.0001"), std::string("0.0001"));
    CHECK_EQ(dump("0.00001"), std::string("1e-05"));
    CHECK_EQ(dump("1.5E-7"), std::string("1.5e-07"));
    CHECK_EQ(dump("-0.0"), std::string("-0.0"));
    CHECK_EQ(dump("0e0"), std::string("0.0"));
    CHECK_EQ(dump("0.1"), std::string("0.1"));
    CHECK_EQ(dump("100e-2"), std::string("1.0"));
    CHECK_EQ(dump("1.7976931348623157e308"), std::string("1.7976931348623157e+308"));
    CHECK_EQ(dump("5e-324"), std::string("5e-324"));
    CHECK_EQ(dump("123.456"), std::string("123.456"));
    CHECK_EQ(dump("1e400"), std::string("Infinity"));
    CHECK_EQ(dump("-0"), std::string("0"));
    CHECK_EQ(dump("-12"), std::string("-12"));
    // Strings: json.dumps escapes, non-ASCII kept (ensure_ascii=False), '/' and DEL not escaped.
    CHECK_EQ(dump(R"("q\"b\\n\nt\tr\rb\bf\f\u0001\u001f/\u007f")"),
             std::string("\"q\\\"b\\\\n\\nt\\tr\\rb\\bf\\f\\u0001\\u001f/\x7f\""));
    CHECK_EQ(dump(R"("\u00e9\ud83d\ude00")"), std::string("\"\xc3\xa9\xf0\x9f\x98\x80\""));
    CHECK_EQ(dump(R"({"k\"ey":1})"), std::string(R"({"k\"ey":1})"));
    // A dump parses back to the same dump.
    const std::string_view src = R"([{"z":{"b":[1.5,"\u00e9",-3,1e-9,12345678901234567890123]},"a":null,"z2":[[[]]]}])";
    const std::string once = dump(src);
    CHECK_EQ(dump(once), once);
    CHECK_EQ(once, std::string("[{\"z\":{\"b\":[1.5,\"\xc3\xa9\",-3,1e-09,12345678901234567890123]},\"a\":null,\"z2\":[[[]]]}]"));
    // A subtree on its own.
    json_doc d;
    REQUIRE(json_lite_parse(R"({"a":{"b":[1,{"c":2}]},"d":3})", d));
    CHECK_EQ(json_lite_dump(d, *d.find(d.root(), "a")), std::string(R"({"b":[1,{"c":2}]})"));
    CHECK_EQ(json_lite_dump(d, *d.find(d.root(), "d")), std::string("3"));
}

TEST(json_doc_reuse_and_failure_state) {
    json_doc d;
    REQUIRE(json_lite_parse(R"([{"bbox_2d":[1,2,3,4]}, "long string value", [1,2,3]])", d));
    const size_t nodes = d.nodes.size();
    CHECK_EQ(nodes, size_t(12));
    CHECK(!json_lite_parse("[1,", d));
    CHECK(!d.ok);
    CHECK(!d.error_message.empty());
    CHECK(d.root().type == jtype::null);  // root() stays usable after a failure
    REQUIRE(json_lite_parse("[5]", d));
    CHECK(d.ok);
    CHECK(d.error_message.empty());
    CHECK_EQ(d.nodes.size(), size_t(2));
    CHECK_EQ(d.nodes[1].i, int64_t(5));
    CHECK(d.nodes.capacity() >= nodes);  // storage kept
    // Strings from an earlier parse do not leak into the next one.
    REQUIRE(json_lite_parse("\"x\"", d));
    CHECK_EQ(d.str(d.root()), std::string_view("x"));
    CHECK_EQ(d.strings.size(), size_t(1));
}

AFF_TEST_MAIN()
