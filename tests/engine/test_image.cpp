// Tests of image.h's mask rule: one rule for every reader of mask files (> 0 for lossless label images,
// >= 128 for lossy JPEG, a threshold, label values), told by the bytes, not the file name.
//
// The PNG and BMP files are written here BY HAND (PNG: zlib "stored" blocks, CRC-32 and Adler-32 as
// RFC 1950 / 1951 / the PNG spec define them; BMP: 24-bit bottom-up rows), so their pixel values are
// known exactly and the expected masks are read off the values. The JPEG files come from
// stb_image_write (the engine's writer) of CONSTANT blocks: a flat 8x8 block is coded by its DC term
// alone, so it decodes to its grey level within +-1, far from every threshold used below.
#include "aff/image.h"

#include <cstdint>
#include <string>
#include <vector>

#include <stb/stb_image_write.h>

#include "check.h"

namespace {

uint32_t crc32(const std::vector<uint8_t>& d, size_t from) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = from; i < d.size(); ++i) {
        c ^= d[i];
        for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xFFFFFFFFu;
}

void be32(std::vector<uint8_t>& o, uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) o.push_back(uint8_t(v >> s));
}

void chunk(std::vector<uint8_t>& png, const char* type, const std::vector<uint8_t>& data) {
    be32(png, uint32_t(data.size()));
    const size_t start = png.size();
    png.insert(png.end(), type, type + 4);
    png.insert(png.end(), data.begin(), data.end());
    be32(png, crc32(png, start));
}

// A grey PNG (bit depth 8 or 16, colour type 0; or RGB, colour type 2, 8-bit), filter 0 on every row.
std::vector<uint8_t> png_grey(int w, int h, const std::vector<int>& values, int depth = 8, bool rgb = false,
                              const std::vector<int>& rgb_values = {}) {
    std::vector<uint8_t> raw;
    for (int y = 0; y < h; ++y) {
        raw.push_back(0);
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            if (rgb) {
                for (int c = 0; c < 3; ++c) raw.push_back(uint8_t(rgb_values[i * 3 + c]));
            } else if (depth == 16) {
                raw.push_back(uint8_t(values[i] >> 8));
                raw.push_back(uint8_t(values[i] & 0xFF));
            } else {
                raw.push_back(uint8_t(values[i]));
            }
        }
    }
    // zlib: header 78 01, one final stored block, Adler-32.
    std::vector<uint8_t> z = {0x78,
                              0x01,
                              0x01,
                              uint8_t(raw.size() & 0xFF),
                              uint8_t(raw.size() >> 8),
                              uint8_t(~raw.size() & 0xFF),
                              uint8_t((~raw.size() >> 8) & 0xFF)};
    z.insert(z.end(), raw.begin(), raw.end());
    uint32_t a = 1, b = 0;
    for (uint8_t v : raw) {
        a = (a + v) % 65521;
        b = (b + a) % 65521;
    }
    be32(z, (b << 16) | a);
    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    std::vector<uint8_t> ihdr;
    be32(ihdr, uint32_t(w));
    be32(ihdr, uint32_t(h));
    ihdr.insert(ihdr.end(), {uint8_t(depth), uint8_t(rgb ? 2 : 0), 0, 0, 0});
    chunk(png, "IHDR", ihdr);
    chunk(png, "IDAT", z);
    chunk(png, "IEND", {});
    return png;
}

// A 24-bit BMP with R = G = B = value.
std::vector<uint8_t> bmp_grey(int w, int h, const std::vector<int>& values) {
    const int row = (w * 3 + 3) / 4 * 4;
    const uint32_t size = 54 + uint32_t(row * h);
    std::vector<uint8_t> b(size, 0);
    auto le = [&](size_t at, uint32_t v, int n) {
        for (int k = 0; k < n; ++k) b[at + k] = uint8_t(v >> (8 * k));
    };
    b[0] = 'B';
    b[1] = 'M';
    le(2, size, 4);
    le(10, 54, 4);
    le(14, 40, 4);
    le(18, uint32_t(w), 4);
    le(22, uint32_t(h), 4);
    le(26, 1, 2);
    le(28, 24, 2);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                b[54 + size_t(h - 1 - y) * row + x * 3 + c] = uint8_t(values[size_t(y) * w + x]);
    return b;
}

void append(void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(ctx);
    v->insert(v->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
}

// A 16 x 8 grey JPEG: the left 8x8 block at `left`, the right one at `right`.
std::vector<uint8_t> jpeg_two_blocks(int left, int right) {
    std::vector<uint8_t> px(16 * 8);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 16; ++x) px[size_t(y) * 16 + x] = uint8_t(x < 8 ? left : right);
    std::vector<uint8_t> out;
    stbi_write_jpg_to_func(append, &out, 16, 8, 1, px.data(), 95);
    return out;
}

std::vector<int> bits(const aff::mask& m) {
    std::vector<int> v;
    for (int y = 0; y < m.height(); ++y)
        for (int x = 0; x < m.width(); ++x) v.push_back(m.view().at(x, y) ? 1 : 0);
    return v;
}

const std::vector<int> kLabels = {0, 1, 2, 3, 127, 128, 200, 255};  // 4 x 2

}  // namespace

TEST(sniff_tells_the_format_by_its_bytes) {
    const auto png = png_grey(4, 2, kLabels);
    CHECK(aff::image_sniff(png.data(), png.size()) == aff::image_format::png);
    const auto bmp = bmp_grey(4, 2, kLabels);
    CHECK(aff::image_sniff(bmp.data(), bmp.size()) == aff::image_format::bmp);
    const auto jpg = jpeg_two_blocks(0, 255);
    CHECK(aff::image_sniff(jpg.data(), jpg.size()) == aff::image_format::jpeg);
    CHECK(aff::image_format_lossy(aff::image_format::jpeg));
    CHECK(!aff::image_format_lossy(aff::image_format::png));
    const uint8_t junk[3] = {1, 2, 3};
    CHECK(aff::image_sniff(junk, 3) == aff::image_format::other);
    CHECK(aff::image_sniff(junk, 0) == aff::image_format::unknown);
}

// Lossless: any non-zero value; 7 of the 8 pixels.
TEST(png_and_bmp_foreground_is_any_non_zero_value) {
    for (const auto& bytes : {png_grey(4, 2, kLabels), bmp_grey(4, 2, kLabels)}) {
        aff::mask_read_info how;
        auto m = aff::image_decode_mask(bytes.data(), bytes.size(), {}, &how);
        CHECK(m.has_value());
        if (!m) continue;
        CHECK_EQ(m->width(), 4);
        CHECK_EQ(m->height(), 2);
        CHECK(bits(*m) == std::vector<int>({0, 1, 1, 1, 1, 1, 1, 1}));
        CHECK(!how.lossy);
        CHECK_EQ(how.threshold, 1);
    }
    const auto png = png_grey(4, 2, kLabels);
    aff::mask_read_info how;
    CHECK(aff::image_decode_mask(png.data(), png.size(), {}, &how).has_value());
    CHECK_EQ(aff::mask_read_rule_text(how), std::string("PNG: foreground is any non-zero value (> 0)"));
}

TEST(a_threshold_applies_to_every_format) {
    const auto png = png_grey(4, 2, kLabels);
    auto m = aff::image_decode_mask(png.data(), png.size(), {128, {}});
    CHECK(m.has_value());
    if (m) CHECK(bits(*m) == std::vector<int>({0, 0, 0, 0, 0, 1, 1, 1}));
    m = aff::image_decode_mask(png.data(), png.size(), {3, {}});
    if (m) CHECK(bits(*m) == std::vector<int>({0, 0, 0, 1, 1, 1, 1, 1}));
    auto bad = aff::image_decode_mask(png.data(), png.size(), {256, {}});
    CHECK(!bad.has_value());
    if (!bad) CHECK(bad.error().code == aff::errc::invalid_argument);
}

TEST(label_values_pick_one_part_of_a_label_map) {
    const auto png = png_grey(4, 2, kLabels);
    aff::mask_read_info how;
    auto m = aff::image_decode_mask(png.data(), png.size(), {0, {2}}, &how);
    CHECK(m.has_value());
    if (m) CHECK(bits(*m) == std::vector<int>({0, 0, 1, 0, 0, 0, 0, 0}));
    CHECK_EQ(aff::mask_read_rule_text(how), std::string("PNG: foreground is value 2"));
    m = aff::image_decode_mask(png.data(), png.size(), {0, {1, 255}});
    if (m) CHECK(bits(*m) == std::vector<int>({0, 1, 0, 0, 0, 0, 0, 1}));
    // A BMP stores grey as R = G = B: accepted.
    const auto bmp = bmp_grey(4, 2, kLabels);
    m = aff::image_decode_mask(bmp.data(), bmp.size(), {0, {3}});
    CHECK(m.has_value());
    if (m) CHECK(bits(*m) == std::vector<int>({0, 0, 0, 1, 0, 0, 0, 0}));
    // A colour PNG (one pixel with R != G): refused, not guessed.
    std::vector<int> rgb;
    for (int v : kLabels) rgb.insert(rgb.end(), {v, v, v});
    rgb[4] = 9;
    const auto colour = png_grey(4, 2, {}, 8, true, rgb);
    auto r = aff::image_decode_mask(colour.data(), colour.size(), {0, {3}});
    CHECK(!r.has_value());
    if (!r) CHECK(r.error().message.find("grey") != std::string::npos);
    // Out of range for an 8-bit file.
    CHECK(!aff::image_decode_mask(png.data(), png.size(), {0, {256}}).has_value());
}

// 16-bit grey: > 0 on the 16-bit values (labels 1 and 300 count), a threshold T as 257 T, labels exact.
TEST(sixteen_bit_label_images) {
    const std::vector<int> v = {0, 1, 300, 32896, 32895, 65535};  // 128 * 257 = 32896
    const auto png = png_grey(3, 2, v, 16);
    auto m = aff::image_decode_mask(png.data(), png.size());
    CHECK(m.has_value());
    if (m) CHECK(bits(*m) == std::vector<int>({0, 1, 1, 1, 1, 1}));
    m = aff::image_decode_mask(png.data(), png.size(), {128, {}});
    if (m) CHECK(bits(*m) == std::vector<int>({0, 0, 0, 1, 0, 1}));
    m = aff::image_decode_mask(png.data(), png.size(), {0, {300}});
    CHECK(m.has_value());
    if (m) CHECK(bits(*m) == std::vector<int>({0, 0, 1, 0, 0, 0}));
}

// JPEG: grey >= 128 by default. Blocks at 60 (noise-like: non-zero, below 128) and 200.
TEST(jpeg_foreground_is_grey_at_least_128) {
    const auto jpg = jpeg_two_blocks(60, 200);
    aff::mask_read_info how;
    auto m = aff::image_decode_mask(jpg.data(), jpg.size(), {}, &how);
    CHECK(m.has_value());
    if (!m) return;
    CHECK(how.lossy);
    CHECK_EQ(how.threshold, 128);
    CHECK_EQ(aff::mask_read_rule_text(how), std::string("JPEG (lossy): foreground is grey >= 128"));
    int left = 0, right = 0;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 16; ++x) (x < 8 ? left : right) += m->view().at(x, y) ? 1 : 0;
    CHECK_EQ(left, 0);
    CHECK_EQ(right, 64);
    // --threshold 30: both blocks.
    m = aff::image_decode_mask(jpg.data(), jpg.size(), {30, {}});
    CHECK(m.has_value());
    if (m) {
        int all = 0;
        for (int v : bits(*m)) all += v;
        CHECK_EQ(all, 128);
    }
    // Label values cannot be read from a lossy file.
    auto r = aff::image_decode_mask(jpg.data(), jpg.size(), {0, {200}});
    CHECK(!r.has_value());
    if (!r) CHECK(r.error().message.find("lossy") != std::string::npos);
}

// stb_image 2.27 writes past its Huffman arrays when a DHT table declares more than 256 codes (found by
// tests/fuzz/fuzz_masks.cpp); the engine refuses such a file before stb reads it. The table here is a
// valid JPEG's first DHT table with its 16 code counts set to 17 each (272 codes).
TEST(jpeg_with_an_oversized_huffman_table_is_refused) {
    auto jpg = jpeg_two_blocks(0, 255);
    size_t dht = 0;
    for (size_t i = 2; i + 1 < jpg.size(); ++i)
        if (jpg[i] == 0xFF && jpg[i + 1] == 0xC4) {
            dht = i;
            break;
        }
    CHECK(dht > 0);
    if (dht == 0) return;
    // FF C4, 2 length bytes, 1 class/id byte, then the 16 counts.
    for (size_t k = 0; k < 16; ++k) jpg[dht + 5 + k] = 17;
    for (auto* f :
         {+[](const std::vector<uint8_t>& b) {
              return aff::image_decode_mask(b.data(), b.size()).has_value();
          },
          +[](const std::vector<uint8_t>& b) { return aff::image_probe(b.data(), b.size()).has_value(); },
          +[](const std::vector<uint8_t>& b) {
              return aff::image_decode_rgb(b.data(), b.size()).has_value();
          },
          +[](const std::vector<uint8_t>& b) {
              return aff::image_decode_heatmap(b.data(), b.size()).has_value();
          }})
        CHECK(!f(jpg));
    auto m = aff::image_decode_mask(jpg.data(), jpg.size());
    if (!m) {
        CHECK(m.error().code == aff::errc::parse_error);
        CHECK(m.error().message.find("Huffman table") != std::string::npos);
        CHECK(m.error().message.find("272 codes") != std::string::npos);
    }
}

TEST(broken_files_are_errors) {
    auto png = png_grey(4, 2, kLabels);
    png.resize(png.size() / 2);
    auto m = aff::image_decode_mask(png.data(), png.size());
    CHECK(!m.has_value());
    if (!m) CHECK(m.error().code == aff::errc::parse_error);
    CHECK(!aff::image_decode_mask(nullptr, 0).has_value());
}

AFF_TEST_MAIN()
