// libFuzzer target for the mask readers: mask images (PNG, JPEG, BMP, ... through stb_image, under the
// rule of image.h), MAT-files (matfile.h, UMD's gt_label) and COCO RLE as JSON / compressed strings
// (dataset.h rle_parse_json, rle.h rle_from_string). Built and run by tools/fuzz.sh masks; README.md here.
//
// The first input byte picks the reader (and, for images, the rule); the rest is the file. Besides
// crashes and sanitizer reports, it aborts when one of these does not hold:
//  - images: a decoded mask has the size image_probe reads from the header, only 0/1 pixels; a higher
//    threshold never adds a pixel (monotone); label V > 0 picks a subset of the "> 0" mask of a lossless
//    file and label 0 its complement; the rule text names what was applied; refusals are errors with a
//    message, never a crash; sizes above the pixel limit are refused before decoding;
//  - MAT: every array holds numel() values and numel() is the product of its dims; mat_to_u8 succeeds
//    only on integers 0..255 and gives them back unchanged;
//  - RLE: a parsed RLE's counts sum to H * W, its compressed string parses back to the same counts, and
//    (for sizes that are cheap to decode) the decoded mask's area is rle_area.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "aff/dataset.h"
#include "aff/image.h"
#include "aff/matfile.h"
#include "aff/rle.h"

namespace {

[[noreturn]] void fail(const char* what) {
    std::fprintf(stderr, "invariant violated: %s\n", what);
    std::abort();
}

#define FUZZ_CHECK(cond)          \
    do {                          \
        if (!(cond)) fail(#cond); \
    } while (0)

constexpr int64_t kMaxPixels = int64_t(1) << 22;  // keeps every decode cheap

void check_error(const aff::error& e) {
    FUZZ_CHECK(e.code != aff::errc::ok);
    FUZZ_CHECK(!e.message.empty());
}

void fuzz_image(uint8_t mode, const uint8_t* data, size_t size) {
    aff::mask_read_rule base;
    base.max_pixels = kMaxPixels;
    aff::mask_read_info how;
    aff::result<aff::mask> m = aff::image_decode_mask(data, size, base, &how);
    if (!m) {
        check_error(m.error());
        return;
    }
    aff::result<aff::extent> probe = aff::image_probe(data, size);
    FUZZ_CHECK(probe.has_value());
    FUZZ_CHECK(probe->width == m->width() && probe->height == m->height());
    FUZZ_CHECK(int64_t(m->width()) * m->height() <= kMaxPixels);
    FUZZ_CHECK(how.lossy == aff::image_format_lossy(aff::image_sniff(data, size)));
    FUZZ_CHECK(how.threshold == (how.lossy ? aff::lossy_mask_threshold : 1));
    FUZZ_CHECK(!aff::mask_read_rule_text(how).empty());
    const size_t n = size_t(m->width()) * size_t(m->height());
    for (size_t i = 0; i < n; ++i) FUZZ_CHECK(m->data()[i] <= 1);

    // A threshold above the default never adds a pixel.
    aff::mask_read_rule hi = base;
    hi.threshold = 1 + (mode % 255);
    aff::result<aff::mask> t = aff::image_decode_mask(data, size, hi);
    FUZZ_CHECK(t.has_value());
    aff::result<aff::mask> one = how.lossy ? aff::image_decode_mask(data, size, {1, {}, kMaxPixels}) : m;
    FUZZ_CHECK(one.has_value());
    for (size_t i = 0; i < n; ++i) FUZZ_CHECK(t->data()[i] <= one->data()[i]);

    // Labels: refused on lossy files; else a subset of "> 0" (V > 0) or its complement (V = 0).
    aff::mask_read_rule lab = base;
    lab.labels = {int(mode)};
    aff::result<aff::mask> l = aff::image_decode_mask(data, size, lab);
    if (!l) {
        check_error(l.error());
        FUZZ_CHECK(l.error().code == aff::errc::invalid_argument);
        return;
    }
    FUZZ_CHECK(!how.lossy);
    for (size_t i = 0; i < n; ++i) {
        if (mode == 0)
            FUZZ_CHECK(l->data()[i] == 1 - m->data()[i]);
        else
            FUZZ_CHECK(l->data()[i] <= m->data()[i]);
    }
}

void fuzz_mat(const uint8_t* data, size_t size) {
    aff::mat_parse_options opt;
    opt.max_elements = kMaxPixels;
    aff::result<aff::mat_file> f = aff::mat_parse(data, size, opt);
    if (!f) {
        check_error(f.error());
        return;
    }
    for (const aff::mat_array& a : f->arrays) {
        int64_t p = 1;
        for (int64_t d : a.dims) {
            FUZZ_CHECK(d >= 0);
            p = d == 0 ? 0 : (p > kMaxPixels ? p : p * d);
        }
        FUZZ_CHECK(a.numel() == p);
        FUZZ_CHECK(int64_t(a.real.size()) == a.numel());
        std::vector<uint8_t> u8;
        aff::status s = aff::mat_to_u8(a, u8);
        if (!s) {
            check_error(s.error());
            continue;
        }
        FUZZ_CHECK(u8.size() == a.real.size());
        for (size_t i = 0; i < u8.size(); ++i) FUZZ_CHECK(double(u8[i]) == a.real[i]);
    }
}

void check_rle(const aff::rle& r) {
    uint64_t sum = 0;
    for (uint32_t c : r.counts) sum += c;
    FUZZ_CHECK(sum == uint64_t(r.height) * uint64_t(r.width));
    const std::string s = aff::rle_to_string(r);
    aff::result<aff::rle> back = aff::rle_from_string(s, r.height, r.width);
    FUZZ_CHECK(back.has_value());
    FUZZ_CHECK(back->counts == r.counts);
    if (int64_t(r.height) * r.width <= kMaxPixels) {
        aff::mask m = aff::rle_to_mask(r);
        uint64_t area = 0;
        for (size_t i = 0; i < size_t(r.height) * size_t(r.width); ++i) area += m.data()[i];
        FUZZ_CHECK(area == aff::rle_area(r));
        FUZZ_CHECK(aff::rle_area(aff::rle_encode(m.view())) == area);
    }
}

void fuzz_rle(uint8_t mode, const uint8_t* data, size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    aff::result<aff::rle> r = aff::rle_parse_json(text);
    if (r)
        check_rle(*r);
    else
        check_error(r.error());
    // The same bytes as a compressed counts string of a small size picked by `mode`.
    const int h = 1 + (mode & 0x0F), w = 1 + (mode >> 4);
    aff::result<aff::rle> s = aff::rle_from_string(text, h, w);
    if (s)
        check_rle(*s);
    else
        check_error(s.error());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 2) return 0;
    const uint8_t which = data[0] % 3, mode = data[1];
    data += 2;
    size -= 2;
    if (which == 0)
        fuzz_image(mode, data, size);
    else if (which == 1)
        fuzz_mat(data, size);
    else
        fuzz_rle(mode, data, size);
    return 0;
}
