#include "unicode.h"

#include <algorithm>
#include <cassert>
#include <unordered_map>
#include <vector>

namespace aff::detail {

namespace {

// Code points below this have their flags in a flat table (built once); the rest use the runs.
constexpr uint32_t k_flat_limit = 0x30000;

const std::vector<uint8_t>& flat_flags() {
    static const std::vector<uint8_t> table = [] {
        std::vector<uint8_t> t(k_flat_limit, 0);
        for (size_t r = 0; r < k_class_runs_size; ++r) {
            uint32_t a = k_class_runs[r].first;
            if (a >= k_flat_limit) break;
            uint32_t b =
                r + 1 < k_class_runs_size ? std::min(k_class_runs[r + 1].first, k_flat_limit) : k_flat_limit;
            std::fill(t.begin() + a, t.begin() + b, k_class_runs[r].value);
        }
        return t;
    }();
    return table;
}

uint8_t run_lookup(const unicode_run* runs, size_t n, uint32_t cp) {
    // The last run whose first <= cp (runs[0].first == 0).
    size_t lo = 0, hi = n;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (runs[mid].first <= cp)
            lo = mid;
        else
            hi = mid;
    }
    return runs[lo].value;
}

const unicode_decomp* decomp_find(uint32_t cp) {
    const unicode_decomp* end = k_decomp + k_decomp_size;
    const unicode_decomp* it =
        std::lower_bound(k_decomp, end, cp, [](const unicode_decomp& d, uint32_t c) { return d.cp < c; });
    return it != end && it->cp == cp ? it : nullptr;
}

const std::unordered_map<uint64_t, uint32_t>& composition_map() {
    static const std::unordered_map<uint64_t, uint32_t> map = [] {
        std::unordered_map<uint64_t, uint32_t> m;
        for (size_t i = 0; i < k_decomp_size; ++i)
            if (k_decomp[i].composes)
                m[(uint64_t(k_decomp[i].first) << 32) | k_decomp[i].second] = k_decomp[i].cp;
        return m;
    }();
    return map;
}

// Hangul syllables (ref: The Unicode Standard, chapter 3.12 "Conjoining Jamo Behavior").
constexpr uint32_t k_s_base = 0xAC00, k_l_base = 0x1100, k_v_base = 0x1161, k_t_base = 0x11A7;
constexpr uint32_t k_l_count = 19, k_v_count = 21, k_t_count = 28;
constexpr uint32_t k_n_count = k_v_count * k_t_count, k_s_count = k_l_count * k_n_count;

// Invalid bytes travel through NFC as 0x80000000 | byte: class 0, composing with nothing.
constexpr uint32_t k_raw_byte = 0x80000000u;

void decompose(uint32_t cp, std::vector<uint32_t>& out) {
    if (cp >= k_s_base && cp < k_s_base + k_s_count) {
        uint32_t s = cp - k_s_base;
        out.push_back(k_l_base + s / k_n_count);
        out.push_back(k_v_base + (s % k_n_count) / k_t_count);
        if (s % k_t_count != 0) out.push_back(k_t_base + s % k_t_count);
        return;
    }
    if (const unicode_decomp* d = cp < 0x110000 ? decomp_find(cp) : nullptr) {
        decompose(d->first, out);
        if (d->second) decompose(d->second, out);
        return;
    }
    out.push_back(cp);
}

uint32_t compose(uint32_t a, uint32_t b) {
    if (a >= k_l_base && a < k_l_base + k_l_count && b >= k_v_base && b < k_v_base + k_v_count)
        return k_s_base + ((a - k_l_base) * k_v_count + (b - k_v_base)) * k_t_count;
    if (a >= k_s_base && a < k_s_base + k_s_count && (a - k_s_base) % k_t_count == 0 && b > k_t_base &&
        b < k_t_base + k_t_count)
        return a + (b - k_t_base);
    if ((a | b) & k_raw_byte) return 0;
    const auto& m = composition_map();
    auto it = m.find((uint64_t(a) << 32) | b);
    return it == m.end() ? 0 : it->second;
}

uint8_t ccc_of(uint32_t cp) {
    return (cp & k_raw_byte) ? 0 : unicode_ccc(cp);
}

}  // namespace

uint32_t utf8_next(std::string_view s, size_t i, size_t& len) {
    const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
    unsigned char c = b(i);
    len = 1;
    if (c < 0x80) return c;
    size_t n;
    uint32_t cp;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c >= 0xC2 && c <= 0xDF) {
        n = 2;
        cp = c & 0x1F;
    } else if (c >= 0xE0 && c <= 0xEF) {
        n = 3;
        cp = c & 0x0F;
        if (c == 0xE0) lo = 0xA0;
        if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
        n = 4;
        cp = c & 0x07;
        if (c == 0xF0) lo = 0x90;
        if (c == 0xF4) hi = 0x8F;
    } else {
        return k_invalid_cp;
    }
    if (i + n > s.size()) return k_invalid_cp;
    for (size_t k = 1; k < n; ++k) {
        unsigned char d = b(i + k);
        if (d < (k == 1 ? lo : 0x80) || d > (k == 1 ? hi : 0xBF)) return k_invalid_cp;
        cp = (cp << 6) | (d & 0x3F);
    }
    len = n;
    return cp;
}

void utf8_append(std::string& out, uint32_t cp) {
    assert(cp < 0x110000);
    if (cp < 0x80) {
        out += char(cp);
    } else if (cp < 0x800) {
        out += char(0xC0 | (cp >> 6));
        out += char(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        out += char(0xE0 | (cp >> 12));
        out += char(0x80 | ((cp >> 6) & 0x3F));
        out += char(0x80 | (cp & 0x3F));
    } else {
        out += char(0xF0 | (cp >> 18));
        out += char(0x80 | ((cp >> 12) & 0x3F));
        out += char(0x80 | ((cp >> 6) & 0x3F));
        out += char(0x80 | (cp & 0x3F));
    }
}

uint8_t unicode_flags(uint32_t cp) {
    if (cp < k_flat_limit) return flat_flags()[cp];
    if (cp >= 0x110000) return 0;
    return run_lookup(k_class_runs, k_class_runs_size, cp);
}

uint8_t unicode_ccc(uint32_t cp) {
    if (cp < 0x300 || cp >= 0x110000) return 0;
    return run_lookup(k_ccc_runs, k_ccc_runs_size, cp);
}

bool unicode_nfc_quick(std::string_view text) {
    for (size_t i = 0; i < text.size();) {
        if (static_cast<unsigned char>(text[i]) < 0x80) {
            ++i;
            continue;
        }
        size_t len;
        uint32_t cp = utf8_next(text, i, len);
        if (cp != k_invalid_cp && (unicode_flags(cp) & k_uc_nfc_unstable)) return false;
        i += len;
    }
    return true;
}

// Full NFC of a region (decompose, reorder, compose), appended to `s`.
static void nfc_region(std::string_view text, std::string& s) {
    // 1. Full canonical decomposition.
    std::vector<uint32_t> d;
    d.reserve(text.size() + 8);
    for (size_t i = 0; i < text.size();) {
        size_t len;
        uint32_t cp = utf8_next(text, i, len);
        if (cp == k_invalid_cp)
            d.push_back(k_raw_byte | static_cast<unsigned char>(text[i]));
        else
            decompose(cp, d);
        i += len;
    }
    // 2. Canonical ordering: a stable sort by combining class within each run of non-starters.
    for (size_t i = 1; i < d.size(); ++i) {
        uint8_t c = ccc_of(d[i]);
        if (c == 0) continue;
        size_t j = i;
        while (j > 0 && ccc_of(d[j - 1]) > c) {
            std::swap(d[j - 1], d[j]);
            --j;
        }
    }
    // 3. Canonical composition (ref: UAX #15, "Canonical Composition Algorithm").
    if (!d.empty()) {
        size_t starter = 0, out = 1;
        int last_class = ccc_of(d[0]) == 0 ? 0 : 256;
        for (size_t i = 1; i < d.size(); ++i) {
            uint32_t ch = d[i];
            int ch_class = ccc_of(ch);
            uint32_t comp = last_class == 256 ? 0 : compose(d[starter], ch);
            if (comp != 0 && (last_class < ch_class || last_class == 0)) {
                d[starter] = comp;
            } else {
                if (ch_class == 0) starter = out;
                last_class = ch_class;
                d[out++] = ch;
            }
        }
        d.resize(out);
    }
    for (uint32_t cp : d) {
        if (cp & k_raw_byte)
            s += char(cp & 0xFF);
        else
            utf8_append(s, cp);
    }
}

// NFC only rewrites the regions around NFC-unstable characters: a stable character (class 0, NFC quick
// check Yes) is a boundary that composition never crosses (ref: UAX #15, "Stable Code Points"), so a
// region runs from the stable character before an unstable one to the next stable character.
std::string unicode_nfc(std::string_view text) {
    std::string s;
    s.reserve(text.size());
    size_t i = 0, copied = 0, prev = 0;  // prev: start of the last stable character seen
    bool have_prev = false;
    while (i < text.size()) {
        size_t len = 1;
        uint32_t cp = static_cast<unsigned char>(text[i]);
        if (cp >= 0x80) cp = utf8_next(text, i, len);
        const bool unstable = cp != k_invalid_cp && cp >= 0x80 && (unicode_flags(cp) & k_uc_nfc_unstable);
        if (!unstable) {
            prev = i;
            have_prev = true;
            i += len;
            continue;
        }
        const size_t r = have_prev && prev >= copied ? prev : i;
        size_t q = i + len;
        while (q < text.size()) {
            size_t l = 1;
            uint32_t c = static_cast<unsigned char>(text[q]);
            if (c >= 0x80) c = utf8_next(text, q, l);
            if (c == k_invalid_cp || c < 0x80 || !(unicode_flags(c) & k_uc_nfc_unstable)) break;
            q += l;
        }
        s.append(text.data() + copied, r - copied);
        nfc_region(text.substr(r, q - r), s);
        copied = i = q;
        have_prev = false;
    }
    s.append(text.data() + copied, text.size() - copied);
    return s;
}

std::string utf8_lossy(std::string_view bytes) {
    std::string out;
    out.reserve(bytes.size());
    for (size_t i = 0; i < bytes.size();) {
        unsigned char c = static_cast<unsigned char>(bytes[i]);
        if (c < 0x80) {
            out += char(c);
            ++i;
            continue;
        }
        size_t len;
        if (utf8_next(bytes, i, len) != k_invalid_cp) {
            out.append(bytes.data() + i, len);
            i += len;
            continue;
        }
        // Skip the maximal subpart: the lead byte and the continuation bytes that still fit it.
        size_t n = 0;
        unsigned char lo = 0x80, hi = 0xBF;
        if (c >= 0xC2 && c <= 0xDF)
            n = 2;
        else if (c >= 0xE0 && c <= 0xEF) {
            n = 3;
            if (c == 0xE0) lo = 0xA0;
            if (c == 0xED) hi = 0x9F;
        } else if (c >= 0xF0 && c <= 0xF4) {
            n = 4;
            if (c == 0xF0) lo = 0x90;
            if (c == 0xF4) hi = 0x8F;
        }
        size_t k = 1;
        while (n && k < n && i + k < bytes.size()) {
            unsigned char d = static_cast<unsigned char>(bytes[i + k]);
            if (d < (k == 1 ? lo : 0x80) || d > (k == 1 ? hi : 0xBF)) break;
            ++k;
        }
        out += "\xEF\xBF\xBD";
        i += k;
    }
    return out;
}

}  // namespace aff::detail
