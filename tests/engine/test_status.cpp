// Tests of status.h: stable error-code names, error_string formatting, result<T> and status.
// The format is "file:line:col: field: message [code]" with absent parts left out (status.h).
#include "aff/status.h"

#include <string>

#include "check.h"

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

aff::result<int> half(int v) {
    if (v % 2) return aff::make_error(aff::errc::invalid_argument, "odd value", "v");
    return v / 2;
}

}  // namespace

TEST(status_errc_names) {
    // Names are stable: they appear in messages and JSON reports.
    CHECK_EQ(std::string(aff::errc_name(aff::errc::ok)), std::string("ok"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::invalid_argument)), std::string("invalid_argument"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::parse_error)), std::string("parse_error"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::missing_field)), std::string("missing_field"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::wrong_type)), std::string("wrong_type"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::invalid_rle)), std::string("invalid_rle"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::size_mismatch)), std::string("size_mismatch"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::unknown_id)), std::string("unknown_id"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::duplicate_id)), std::string("duplicate_id"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::io_error)), std::string("io_error"));
    CHECK_EQ(std::string(aff::errc_name(aff::errc::unsupported)), std::string("unsupported"));
    // and their numbers never change
    CHECK_EQ(int(aff::errc::invalid_rle), 5);
    CHECK_EQ(int(aff::errc::unsupported), 10);
}

TEST(status_error_string_all_parts) {
    aff::error e = aff::make_error(aff::errc::invalid_rle, "counts sum to 11, expected 12", "gt.masks[1].counts");
    e.file = "data/samples.jsonl";
    e.line = 37;
    e.column = 120;
    const std::string s = aff::error_string(e);
    CHECK(contains(s, "data/samples.jsonl"));
    CHECK(contains(s, "37"));
    CHECK(contains(s, "gt.masks[1].counts"));
    CHECK(contains(s, "counts sum to 11, expected 12"));
    CHECK(contains(s, "invalid_rle"));
    // order: file:line first, then field, message, and the code in brackets at the end
    CHECK(s.rfind("data/samples.jsonl:37:", 0) == 0);
    const size_t field = s.find("gt.masks[1].counts"), message = s.find("counts sum to 11");
    CHECK(field != std::string::npos && message != std::string::npos && field < message);
    const std::string tail = "[invalid_rle]";
    CHECK(s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0);
    CHECK(contains(s, "120") || contains(s, "121"));  // the byte column (0-based, or shown 1-based)
}

TEST(status_error_string_absent_parts) {
    // Only a message and a code: nothing else, no stray separators.
    aff::error m = aff::make_error(aff::errc::parse_error, "malformed JSON");
    const std::string s = aff::error_string(m);
    CHECK(contains(s, "malformed JSON"));
    CHECK(contains(s, "[parse_error]"));
    CHECK(s.rfind(":", 0) != 0);  // does not start with a separator
    CHECK(!contains(s, "::"));
    CHECK(!contains(s, "-1"));  // column -1 means unknown: not printed
    // file and line without a field
    aff::error f = aff::make_error(aff::errc::io_error, "cannot open");
    f.file = "preds.jsonl";
    f.line = 2;
    const std::string t = aff::error_string(f);
    CHECK(t.rfind("preds.jsonl:2", 0) == 0);
    CHECK(contains(t, "cannot open"));
    CHECK(contains(t, "[io_error]"));
    CHECK(!contains(t, "-1"));
    // a field without a file
    aff::error g = aff::make_error(aff::errc::missing_field, "required field 'id' is missing", "id");
    const std::string u = aff::error_string(g);
    CHECK(contains(u, "id"));
    CHECK(contains(u, "required field 'id' is missing"));
    CHECK(contains(u, "[missing_field]"));
}

TEST(status_result_value_and_error) {
    aff::result<int> a = half(8);
    REQUIRE(a);
    CHECK(a.has_value());
    CHECK_EQ(a.value(), 4);
    CHECK_EQ(*a, 4);
    aff::result<int> b = half(3);
    REQUIRE(!b);
    CHECK(!b.has_value());
    CHECK_EQ(b.error().code, aff::errc::invalid_argument);
    CHECK_EQ(b.error().message, std::string("odd value"));
    CHECK_EQ(b.error().field, std::string("v"));
    CHECK_EQ(b.error().line, int64_t(0));
    CHECK_EQ(b.error().column, int64_t(-1));
    CHECK(b.error().file.empty());
    aff::status ok = aff::ok();
    CHECK(ok);
    aff::status bad = aff::make_error(aff::errc::unsupported, "later");
    CHECK(!bad);
    CHECK_EQ(bad.error().code, aff::errc::unsupported);
    aff::result<std::string> s = std::string("text");
    REQUIRE(s);
    CHECK_EQ(s->size(), size_t(4));
}

AFF_TEST_MAIN()
