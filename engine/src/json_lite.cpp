// json_lite.cpp - the strict, allocation-light JSON parser of json_lite.h.
//
// Acceptance follows CPython's json.loads (the C scanner of Modules/_json.c, strict mode), which the
// reference reward uses (ref: docs/reference/affordance-r1.md section 4):
//  - whitespace is space, tab, CR, LF only; any value may be the root; nothing but whitespace after it;
//  - numbers match -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][-+]?[0-9]+)? and the longest such prefix is taken
//    ("01" is 0 followed by extra data); '.', 'e' or 'E' make a float, else an integer;
//  - NaN, Infinity and -Infinity are literals (when python_literals);
//  - strings: raw control characters (< 0x20) are errors; \uXXXX takes exactly four hex digits; a high
//    surrogate escape followed by a low surrogate escape is joined, any other surrogate is kept alone
//    (encoded as WTF-8: the 3-byte form of U+D800..U+DFFF);
//  - duplicate keys: the key keeps its first position and takes the last value (a Python dict).
// Error messages start with Python's wording ("Expecting value", "Expecting ',' delimiter", ...) and
// the offsets are the byte positions Python reports as character positions.
//
// The parser is iterative: open containers are kept in json_doc::scratch, so depth costs no stack.
#include "json_lite.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <charconv>

namespace aff::detail {

namespace {

inline bool is_ws(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
inline bool is_digit(char c) { return c >= '0' && c <= '9'; }

inline int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

// Appends code point `cp` (any value up to 0x10FFFF, surrogates included: WTF-8) as UTF-8.
inline void append_utf8(std::string& out, uint32_t cp) {
    if (cp < 0x80) {
        out.push_back(char(cp));
    } else if (cp < 0x800) {
        out.push_back(char(0xC0 | (cp >> 6)));
        out.push_back(char(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
        out.push_back(char(0xE0 | (cp >> 12)));
        out.push_back(char(0x80 | ((cp >> 6) & 0x3F)));
        out.push_back(char(0x80 | (cp & 0x3F)));
    } else {
        out.push_back(char(0xF0 | (cp >> 18)));
        out.push_back(char(0x80 | ((cp >> 12) & 0x3F)));
        out.push_back(char(0x80 | ((cp >> 6) & 0x3F)));
        out.push_back(char(0x80 | (cp & 0x3F)));
    }
}

// A decimal literal (already validated by the scanner) as the nearest double, locale-independent
// where <charconv> parses floating point; out-of-range values become +-inf or +-0 as float() gives.
double parse_double(const char* b, const char* e) {
#if defined(__cpp_lib_to_chars)
    double v = 0;
    const std::from_chars_result r = std::from_chars(b, e, v);
    if (r.ec == std::errc()) return v;
    // Out of range: decide overflow or underflow from the decimal magnitude 0.d * 10^(lead + exp).
    const bool neg = *b == '-';
    const char* p = b + (neg ? 1 : 0);
    int64_t lead = 0;
    const char* q = p;
    while (q < e && is_digit(*q)) ++q;
    if (!(q - p == 1 && *p == '0')) {
        lead = q - p;
    } else if (q < e && *q == '.') {
        const char* f = q + 1;
        while (f < e && *f == '0') ++f, --lead;
    }
    while (q < e && *q != 'e' && *q != 'E') ++q;
    int64_t ex = 0;
    if (q < e) {
        ++q;
        const bool eneg = *q == '-';
        if (*q == '-' || *q == '+') ++q;
        for (; q < e; ++q) ex = std::min<int64_t>(ex * 10 + (*q - '0'), int64_t(1) << 40);
        if (eneg) ex = -ex;
    }
    const double mag = lead + ex > 0 ? HUGE_VAL : 0.0;
    return neg ? -mag : mag;
#else
    // strtod needs a terminated copy; the C locale is the only one under Emscripten.
    char small[64];
    const size_t n = size_t(e - b);
    if (n < sizeof small) {
        std::memcpy(small, b, n);
        small[n] = 0;
        return std::strtod(small, nullptr);
    }
    std::string big(b, n);
    return std::strtod(big.c_str(), nullptr);
#endif
}

class parser {
public:
    parser(std::string_view text, json_doc& doc, const json_options& opt)
        : s_(text.data()), n_(text.size()), doc_(doc), opt_(opt) {}

    bool run();

private:
    bool fail(size_t at, std::string_view message) {
        doc_.ok = false;
        doc_.error_offset = at;
        doc_.error_message.assign(message);
        doc_.nodes.clear();
        doc_.nodes.emplace_back();  // root() stays valid (a null) after a failure
        doc_.scratch.clear();
        return false;
    }
    void skip_ws() {
        while (pos_ < n_ && is_ws(s_[pos_])) ++pos_;
    }
    bool literal(const char* word, size_t len) const {
        return n_ - pos_ >= len && std::memcmp(s_ + pos_, word, len) == 0;
    }
    bool parse_string(uint32_t& begin, uint32_t& len);
    bool parse_number(jnode& nd);
    void close_object(uint32_t obj);

    const char* s_;
    size_t n_;
    size_t pos_ = 0;
    json_doc& doc_;
    const json_options& opt_;
};

// s_[pos_] is the opening quote. Decodes into doc_.strings.
bool parser::parse_string(uint32_t& begin, uint32_t& len) {
    const size_t quote = pos_;
    std::string& out = doc_.strings;
    const size_t start = out.size();
    size_t p = pos_ + 1;
    for (;;) {
        const size_t run = p;
        while (p < n_) {
            const unsigned char c = static_cast<unsigned char>(s_[p]);
            if (c == '"' || c == '\\' || c < 0x20) break;
            ++p;
        }
        out.append(s_ + run, p - run);
        if (p >= n_) return fail(quote, "Unterminated string starting at the quote");
        const char c = s_[p];
        if (c == '"') {
            pos_ = p + 1;
            break;
        }
        if (c != '\\') return fail(p, "Invalid control character (a raw byte below 0x20 in a string; escape it)");
        if (p + 1 >= n_) return fail(quote, "Unterminated string starting at the quote");
        const char esc = s_[p + 1];
        switch (esc) {
            case '"': out.push_back('"'); break;
            case '\\': out.push_back('\\'); break;
            case '/': out.push_back('/'); break;
            case 'b': out.push_back('\b'); break;
            case 'f': out.push_back('\f'); break;
            case 'n': out.push_back('\n'); break;
            case 'r': out.push_back('\r'); break;
            case 't': out.push_back('\t'); break;
            case 'u': {
                // Like CPython, an escape must be followed by at least one more character (an
                // escape at the very end is "Invalid \uXXXX escape", not "Unterminated string").
                auto hex4 = [&](size_t at, uint32_t& v) {  // at: the 'u'
                    if (n_ - at < 6) return false;
                    v = 0;
                    for (size_t k = 1; k <= 4; ++k) {
                        const int h = hex_value(s_[at + k]);
                        if (h < 0) return false;
                        v = v * 16 + uint32_t(h);
                    }
                    return true;
                };
                uint32_t cp = 0;
                if (!hex4(p + 1, cp)) return fail(p + 1, "Invalid \\uXXXX escape (four hex digits expected)");
                size_t next = p + 6;
                if (cp >= 0xD800 && cp <= 0xDBFF && n_ - next >= 7 && s_[next] == '\\' && s_[next + 1] == 'u') {
                    uint32_t lo = 0;
                    if (!hex4(next + 1, lo))
                        return fail(next + 1, "Invalid \\uXXXX escape (four hex digits expected)");
                    if (lo >= 0xDC00 && lo <= 0xDFFF) {
                        cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
                        next += 6;
                    }
                }
                append_utf8(out, cp);
                p = next;
                continue;
            }
            default:
                return fail(p, "Invalid \\escape (only \\\" \\\\ \\/ \\b \\f \\n \\r \\t \\uXXXX are allowed)");
        }
        p += 2;
    }
    if (out.size() > 0xFFFFFFFFu) return fail(quote, "strings longer than 4 GiB in total");
    begin = uint32_t(start);
    len = uint32_t(out.size() - start);
    return true;
}

// s_[pos_] is '-' or a digit.
bool parser::parse_number(jnode& nd) {
    const size_t start = pos_;
    size_t p = pos_;
    const bool neg = s_[p] == '-';
    if (neg) ++p;
    if (p >= n_) return fail(start, "Expecting value");
    if (s_[p] == '0') {
        ++p;
    } else if (s_[p] >= '1' && s_[p] <= '9') {
        while (p < n_ && is_digit(s_[p])) ++p;
    } else {
        return fail(start, "Expecting value");
    }
    const size_t int_end = p;
    bool is_float = false;
    if (p + 1 < n_ && s_[p] == '.' && is_digit(s_[p + 1])) {
        p += 2;
        while (p < n_ && is_digit(s_[p])) ++p;
        is_float = true;
    }
    if (p < n_ && (s_[p] == 'e' || s_[p] == 'E')) {
        size_t q = p + 1;
        if (q < n_ && (s_[q] == '+' || s_[q] == '-')) ++q;
        if (q < n_ && is_digit(s_[q])) {
            while (q < n_ && is_digit(s_[q])) ++q;
            p = q;
            is_float = true;
        }
    }
    pos_ = p;
    if (is_float) {
        nd.type = jtype::number;
        nd.d = parse_double(s_ + start, s_ + p);
        return true;
    }
    nd.type = jtype::integer;
    const size_t digits = int_end - start - (neg ? 1 : 0);
    if (opt_.max_int_digits > 0 && digits > size_t(opt_.max_int_digits))
        return fail(start, "Exceeds the limit (" + std::to_string(opt_.max_int_digits) +
                               " digits) for integer string conversion (Python's int() refuses it)");
    const char* d = s_ + start + (neg ? 1 : 0);
    if (digits <= 18) {
        int64_t v = 0;
        for (size_t k = 0; k < digits; ++k) v = v * 10 + (d[k] - '0');
        nd.i = neg ? -v : v;
        nd.d = double(nd.i);
        return true;
    }
    uint64_t v = 0;
    bool overflow = digits > 20;
    for (size_t k = 0; k < digits && !overflow; ++k) {
        const uint64_t digit = uint64_t(d[k] - '0');
        if (v > (UINT64_MAX - digit) / 10) overflow = true;
        else v = v * 10 + digit;
    }
    const uint64_t limit = neg ? (uint64_t(1) << 63) : (uint64_t(1) << 63) - 1;
    if (!overflow && v <= limit) {
        nd.i = neg ? int64_t(0 - v) : int64_t(v);  // two's complement wrap is exact for -2^63
        nd.d = double(nd.i);
        return true;
    }
    nd.big = true;
    nd.d = parse_double(s_ + start, s_ + p);
    nd.str_begin = uint32_t(doc_.strings.size());
    nd.str_len = uint32_t(p - start);
    doc_.strings.append(s_ + start, p - start);
    return true;
}

// Python dict semantics for duplicate keys: first-seen position, last value, distinct count.
void parser::close_object(uint32_t obj) {
    std::vector<jnode>& nodes = doc_.nodes;
    const uint32_t n = nodes[obj].count;
    if (n < 2) return;
    std::vector<uint32_t>& scratch = doc_.scratch;
    const size_t base = scratch.size();
    for (uint32_t c = nodes[obj].first_child; c != 0; c = nodes[c].next) scratch.push_back(c);
    constexpr uint32_t dead = 0;  // node 0 is the root, never a member
    bool any = false;
    auto key_of = [&](uint32_t node) { return doc_.key(nodes[node]); };
    if (n <= 16) {
        uint32_t* m = scratch.data() + base;
        for (uint32_t j = 1; j < n; ++j) {
            const std::string_view kj = key_of(m[j]);
            for (uint32_t i = 0; i < j; ++i) {
                if (m[i] != dead && key_of(m[i]) == kj) {
                    m[i] = m[j];  // the value of the later duplicate, at the earlier position
                    m[j] = dead;
                    any = true;
                    break;
                }
            }
        }
    } else {
        // Sort positions by (key, position); in each run of equal keys the first position takes the
        // last one's node.
        for (uint32_t k = 0; k < n; ++k) scratch.push_back(k);
        uint32_t* m = scratch.data() + base;
        uint32_t* order = m + n;
        std::sort(order, order + n, [&](uint32_t a, uint32_t b) {
            const int c = key_of(m[a]).compare(key_of(m[b]));
            return c != 0 ? c < 0 : a < b;
        });
        for (uint32_t k = 0; k < n;) {
            uint32_t e = k + 1;
            const std::string_view key = key_of(m[order[k]]);
            while (e < n && key_of(m[order[e]]) == key) ++e;
            if (e - k > 1) {
                any = true;
                m[order[k]] = m[order[e - 1]];
                for (uint32_t r = k + 1; r < e; ++r) m[order[r]] = dead;
            }
            k = e;
        }
    }
    if (any) {
        const uint32_t* m = scratch.data() + base;
        uint32_t count = 0, last = 0;
        for (uint32_t k = 0; k < n; ++k) {
            const uint32_t c = m[k];
            if (c == dead) continue;
            if (last == 0) nodes[obj].first_child = c;
            else nodes[last].next = c;
            last = c;
            ++count;
        }
        nodes[last].next = 0;
        nodes[obj].count = count;
    }
    scratch.resize(base);
}

bool parser::run() {
    doc_.nodes.clear();
    doc_.strings.clear();
    doc_.scratch.clear();
    doc_.ok = false;
    doc_.error_offset = 0;
    doc_.error_message.clear();
    if (n_ >= 0xFFFFFFFFu) return fail(0, "text longer than 4 GiB");
    std::vector<jnode>& nodes = doc_.nodes;
    std::vector<uint32_t>& stack = doc_.scratch;  // pairs: container node, its last child (0: none)
    uint32_t key_begin = 0, key_len = 0;           // the key of the value about to be parsed
    const size_t max_depth = opt_.max_depth > 0 ? size_t(opt_.max_depth) : 0;
    skip_ws();

value:
    if (pos_ >= n_) return fail(pos_, "Expecting value");
    {
        const uint32_t idx = uint32_t(nodes.size());
        nodes.emplace_back();
        jnode& nd = nodes.back();
        nd.offset = uint32_t(pos_);
        if (!stack.empty()) {
            const uint32_t parent = stack[stack.size() - 2];
            uint32_t& last = stack.back();
            if (last == 0) nodes[parent].first_child = idx;
            else nodes[last].next = idx;
            last = idx;
            ++nodes[parent].count;
            if (nodes[parent].type == jtype::object) {
                nd.key_begin = key_begin;
                nd.key_len = key_len;
            }
        }
        const char c = s_[pos_];
        switch (c) {
            case '[':
            case '{': {
                if (stack.size() / 2 >= max_depth)
                    return fail(pos_, "Nesting too deep (more than " + std::to_string(max_depth) +
                                          " nested lists/objects)");
                const bool obj = c == '{';
                nd.type = obj ? jtype::object : jtype::array;
                ++pos_;
                stack.push_back(idx);
                stack.push_back(0);
                skip_ws();
                if (pos_ < n_ && s_[pos_] == (obj ? '}' : ']')) {
                    ++pos_;
                    stack.resize(stack.size() - 2);
                    goto after_value;
                }
                if (obj) goto member_key;
                goto value;
            }
            case '"': {
                uint32_t b = 0, l = 0;
                if (!parse_string(b, l)) return false;
                jnode& sn = nodes[idx];  // parse_string does not touch nodes, but be explicit
                sn.type = jtype::string;
                sn.str_begin = b;
                sn.str_len = l;
                break;
            }
            case 't':
                if (!literal("true", 4)) return fail(pos_, "Expecting value");
                nd.type = jtype::boolean;
                nd.b = true;
                pos_ += 4;
                break;
            case 'f':
                if (!literal("false", 5)) return fail(pos_, "Expecting value");
                nd.type = jtype::boolean;
                pos_ += 5;
                break;
            case 'n':
                if (!literal("null", 4)) return fail(pos_, "Expecting value");
                pos_ += 4;
                break;
            case 'N':
                if (!opt_.python_literals || !literal("NaN", 3)) return fail(pos_, "Expecting value");
                nd.type = jtype::number;
                nd.d = std::nan("");
                pos_ += 3;
                break;
            case 'I':
                if (!opt_.python_literals || !literal("Infinity", 8)) return fail(pos_, "Expecting value");
                nd.type = jtype::number;
                nd.d = HUGE_VAL;
                pos_ += 8;
                break;
            case '-':
                if (pos_ + 1 < n_ && s_[pos_ + 1] == 'I') {
                    if (!opt_.python_literals || !literal("-Infinity", 9)) return fail(pos_, "Expecting value");
                    nd.type = jtype::number;
                    nd.d = -HUGE_VAL;
                    pos_ += 9;
                    break;
                }
                if (!parse_number(nd)) return false;
                break;
            default:
                if (!is_digit(c)) return fail(pos_, "Expecting value");
                if (!parse_number(nd)) return false;
                break;
        }
    }

after_value:
    if (stack.empty()) {
        skip_ws();
        if (pos_ != n_) return fail(pos_, "Extra data (only whitespace may follow the JSON value)");
        doc_.ok = true;
        return true;
    }
    skip_ws();
    {
        const uint32_t top = stack[stack.size() - 2];
        const bool obj = nodes[top].type == jtype::object;
        if (pos_ < n_ && s_[pos_] == ',') {
            ++pos_;
            skip_ws();
            if (obj) goto member_key;
            goto value;
        }
        if (pos_ < n_ && s_[pos_] == (obj ? '}' : ']')) {
            ++pos_;
            stack.resize(stack.size() - 2);
            if (obj) close_object(top);
            goto after_value;
        }
        return fail(pos_, obj ? "Expecting ',' delimiter (or '}' to close the object)"
                              : "Expecting ',' delimiter (or ']' to close the list)");
    }

member_key:
    if (pos_ >= n_ || s_[pos_] != '"') return fail(pos_, "Expecting property name enclosed in double quotes");
    if (!parse_string(key_begin, key_len)) return false;
    skip_ws();
    if (pos_ >= n_ || s_[pos_] != ':') return fail(pos_, "Expecting ':' delimiter (after the property name)");
    ++pos_;
    skip_ws();
    goto value;
}

// Python's repr(float): the shortest digits that round-trip, fixed notation for decimal exponents
// -4 <= e < 16 (with ".0" when integral), else d.ddde+XX.
void append_double(std::string& out, double v) {
    if (std::isnan(v)) {
        out += "NaN";
        return;
    }
    if (std::isinf(v)) {
        out += v < 0 ? "-Infinity" : "Infinity";
        return;
    }
    char buf[40];
    char digits[24];
    int ndig = 0, exp10 = 0;
    for (int prec = 1; prec <= 17; ++prec) {
        std::snprintf(buf, sizeof buf, "%.*e", prec - 1, v);
        // buf: [-]d[.ddd]e[+-]XX; the decimal point may be locale-specific, so skip any non-digit.
        ndig = 0;
        const char* p = buf;
        if (*p == '-') ++p;
        for (; *p && *p != 'e'; ++p)
            if (is_digit(*p)) digits[ndig++] = *p;
        exp10 = std::atoi(p + 1);
        // Rebuild a C-locale literal and check the round trip.
        char lit[48];
        int k = 0;
        if (std::signbit(v)) lit[k++] = '-';
        lit[k++] = digits[0];
        lit[k++] = '.';
        for (int i = 1; i < ndig; ++i) lit[k++] = digits[i];
        if (ndig == 1) lit[k++] = '0';
        k += std::snprintf(lit + k, sizeof lit - size_t(k), "e%d", exp10);
        if (parse_double(lit, lit + k) == v) break;
    }
    while (ndig > 1 && digits[ndig - 1] == '0') --ndig;
    if (std::signbit(v)) out.push_back('-');
    const int decpt = exp10 + 1;  // value = 0.d1d2... * 10^decpt
    if (exp10 >= -4 && exp10 < 16) {
        if (decpt <= 0) {
            out += "0.";
            out.append(size_t(-decpt), '0');
            out.append(digits, size_t(ndig));
        } else if (decpt >= ndig) {
            out.append(digits, size_t(ndig));
            out.append(size_t(decpt - ndig), '0');
            out += ".0";
        } else {
            out.append(digits, size_t(decpt));
            out.push_back('.');
            out.append(digits + decpt, size_t(ndig - decpt));
        }
        return;
    }
    out.push_back(digits[0]);
    if (ndig > 1) {
        out.push_back('.');
        out.append(digits + 1, size_t(ndig - 1));
    }
    std::snprintf(buf, sizeof buf, "e%c%02d", exp10 < 0 ? '-' : '+', exp10 < 0 ? -exp10 : exp10);
    out += buf;
}

void append_scalar(std::string& out, const json_doc& doc, const jnode& n) {
    switch (n.type) {
        case jtype::null: out += "null"; break;
        case jtype::boolean: out += n.b ? "true" : "false"; break;
        case jtype::integer:
            if (n.big) out += doc.str(n);
            else out += std::to_string(n.i);
            break;
        case jtype::number: append_double(out, n.d); break;
        case jtype::string: json_lite_append_string(out, doc.str(n)); break;
        case jtype::array: out += "[]"; break;
        case jtype::object: out += "{}"; break;
    }
}

}  // namespace

bool json_lite_parse(std::string_view text, json_doc& doc, const json_options& opt) {
    parser p(text, doc, opt);
    return p.run();
}

const jnode* json_doc::find(const jnode& obj, std::string_view k) const {
    if (obj.type != jtype::object) return nullptr;
    for (uint32_t c = obj.first_child; c != 0; c = nodes[c].next)
        if (key(nodes[c]) == k) return &nodes[c];
    return nullptr;
}

void json_lite_append_string(std::string& out, std::string_view s) {
    static const char hex[] = "0123456789abcdef";
    out.push_back('"');
    size_t run = 0;
    for (size_t k = 0; k < s.size(); ++k) {
        const unsigned char c = static_cast<unsigned char>(s[k]);
        const char* esc = nullptr;
        switch (c) {
            case '"': esc = "\\\""; break;
            case '\\': esc = "\\\\"; break;
            case '\n': esc = "\\n"; break;
            case '\r': esc = "\\r"; break;
            case '\t': esc = "\\t"; break;
            case '\b': esc = "\\b"; break;
            case '\f': esc = "\\f"; break;
            default: break;
        }
        const bool control = c < 0x20 && !esc;
        // A WTF-8 surrogate: ED A0..BF xx.
        const bool surrogate = c == 0xED && k + 2 < s.size() &&
                               (static_cast<unsigned char>(s[k + 1]) & 0xE0) == 0xA0 &&
                               (static_cast<unsigned char>(s[k + 2]) & 0xC0) == 0x80;
        if (!esc && !control && !surrogate) continue;
        out.append(s.data() + run, k - run);
        if (esc) {
            out += esc;
        } else if (control) {
            out += "\\u00";
            out.push_back(hex[c >> 4]);
            out.push_back(hex[c & 15]);
        } else {
            const uint32_t cp = 0xD000u | ((uint32_t(static_cast<unsigned char>(s[k + 1])) & 0x3F) << 6) |
                                (uint32_t(static_cast<unsigned char>(s[k + 2])) & 0x3F);
            out += "\\u";
            out.push_back(hex[(cp >> 12) & 15]);
            out.push_back(hex[(cp >> 8) & 15]);
            out.push_back(hex[(cp >> 4) & 15]);
            out.push_back(hex[cp & 15]);
            k += 2;
        }
        run = k + 1;
    }
    out.append(s.data() + run, s.size() - run);
    out.push_back('"');
}

void json_lite_append(std::string& out, const json_doc& doc, const jnode& root) {
    struct frame {
        uint32_t next;  // next child to write (0: none left)
        bool obj;
        bool first;
    };
    std::vector<frame> stack;
    auto open = [&](const jnode& n) {
        if ((n.type == jtype::array || n.type == jtype::object) && n.first_child != 0) {
            out.push_back(n.type == jtype::object ? '{' : '[');
            stack.push_back({n.first_child, n.type == jtype::object, true});
        } else {
            append_scalar(out, doc, n);
        }
    };
    open(root);
    while (!stack.empty()) {
        frame& f = stack.back();
        if (f.next == 0) {
            out.push_back(f.obj ? '}' : ']');
            stack.pop_back();
            continue;
        }
        if (!f.first) out.push_back(',');
        f.first = false;
        const jnode& c = doc.nodes[f.next];
        f.next = c.next;
        if (f.obj) {
            json_lite_append_string(out, doc.key(c));
            out.push_back(':');
        }
        open(c);  // may push: `f` is not used afterwards
    }
}

std::string json_lite_dump(const json_doc& doc, const jnode& n) {
    std::string out;
    json_lite_append(out, doc, n);
    return out;
}

const char* jtype_name(jtype t) {
    switch (t) {
        case jtype::null:
            return "null";
        case jtype::boolean:
            return "a boolean";
        case jtype::integer:
            return "an integer";
        case jtype::number:
            return "a number";
        case jtype::string:
            return "a string";
        case jtype::array:
            return "an array";
        case jtype::object:
            return "an object";
    }
    return "?";
}

}  // namespace aff::detail
