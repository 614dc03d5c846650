#include "aff/image.h"

#include <cstdint>
#include <cstring>
#include <string>

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

namespace aff {

namespace {
error decode_error() {
    const char* why = stbi_failure_reason();
    return make_error(errc::parse_error, std::string("cannot decode image: ") + (why ? why : "unknown reason") +
                                             " (is it a PNG/JPEG file, and complete?)");
}
// Where stb_image would see a JPEG: FF, any FF fill bytes, then the SOI marker D8.
size_t jpeg_soi_end(const uint8_t* b, size_t n) {
    if (n < 2 || b[0] != 0xFF) return 0;
    size_t p = 1;
    while (p < n && b[p] == 0xFF) ++p;
    return p < n && b[p] == 0xD8 ? p + 1 : 0;
}

// stb_image 2.27 (Debian's libstb) builds a JPEG Huffman table without checking that its 16 code counts
// add up to at most 256, and then writes past the table's arrays (found by tests/fuzz/fuzz_masks.cpp;
// later stb versions refuse such a table as "bad DHT header"). So every DHT segment stb could reach is
// checked here first: the marker walk mirrors stb's (fill bytes, stand-alone markers, a segment's length,
// entropy-coded data after SOS ending at the first FF that is not FF00 or a restart marker).
status jpeg_tables_check(const uint8_t* b, size_t n) {
    size_t p = jpeg_soi_end(b, n);
    if (p == 0) return ok();
    bool in_scan = false;
    while (p + 1 < n) {
        if (b[p] != 0xFF) {
            ++p;  // entropy-coded data, or junk between segments (stb skips it too)
            continue;
        }
        const uint8_t m = b[p + 1];
        if (m == 0xFF) {
            ++p;
            continue;
        }
        if (in_scan && (m == 0x00 || (m >= 0xD0 && m <= 0xD7))) {
            p += 2;
            continue;
        }
        in_scan = false;
        p += 2;
        if (m == 0x00 || m == 0x01 || m == 0xD8 || (m >= 0xD0 && m <= 0xD7)) continue;
        if (m == 0xD9) break;
        if (p + 2 > n) break;
        const size_t len = (size_t(b[p]) << 8) | b[p + 1];
        if (m == 0xC4) {
            // Tables while the segment lasts (stb reads them the same way, past its end if need be).
            for (size_t q = p + 2; q < p + (len < 2 ? 2 : len) && q < n;) {
                size_t total = 0;
                for (size_t i = 1; i <= 16; ++i) total += q + i < n ? b[q + i] : 0;
                if (total > 256)
                    return make_error(errc::parse_error, "cannot decode image: a JPEG Huffman table (byte " +
                                                             std::to_string(q) + ") holds " +
                                                             std::to_string(total) +
                                                             " codes, more than 256 (the file is corrupt)");
                q += 17 + total;
            }
        }
        if (m == 0xDA) in_scan = true;
        p += len;
    }
    return ok();
}

void append_bytes(void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(ctx);
    const auto* p = static_cast<const uint8_t*>(data);
    v->insert(v->end(), p, p + size);
}
// Pixels (`step` values each, the first one the grey level or label) -> m under the rule in `how`.
// Returns false when labels are asked for and a pixel is not grey (R, G, B differ).
template <class P>
bool fill_mask(const P* px, int step, const mask_read_info& how, mask& m) {
    const size_t n = size_t(m.width()) * size_t(m.height());
    if (!how.labels.empty()) {
        for (size_t i = 0; i < n; ++i) {
            const P* p = px + i * size_t(step);
            if (step >= 3 && (p[1] != p[0] || p[2] != p[0])) return false;
            bool hit = false;
            for (int v : how.labels) hit = hit || uint32_t(p[0]) == uint32_t(v);
            m.data()[i] = hit ? 1 : 0;
        }
        return true;
    }
    // 16-bit files: the same level on the 16-bit scale (255 -> 65535 is a factor of 257); "> 0" stays
    // "> 0" so that labels 1, 2, ... count.
    const uint32_t t =
        how.sixteen_bit && how.threshold > 1 ? uint32_t(how.threshold) * 257u : uint32_t(how.threshold);
    for (size_t i = 0; i < n; ++i) m.data()[i] = uint32_t(px[i * size_t(step)]) >= t ? 1 : 0;
    return true;
}

}  // namespace

result<extent> image_probe(const uint8_t* bytes, size_t size) {
    if (size > size_t(INT32_MAX)) return decode_error();
    if (status s = jpeg_tables_check(bytes, size); !s) return s.error();
    int w = 0, h = 0, c = 0;
    if (!stbi_info_from_memory(bytes, int(size), &w, &h, &c)) return decode_error();
    return extent{w, h};
}

image_format image_sniff(const uint8_t* b, size_t n) {
    if (n >= 8 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0) return image_format::png;
    if (jpeg_soi_end(b, n) > 0) return image_format::jpeg;
    if (n >= 2 && b[0] == 'B' && b[1] == 'M') return image_format::bmp;
    if (n >= 4 && std::memcmp(b, "GIF8", 4) == 0) return image_format::gif;
    return n > 0 ? image_format::other : image_format::unknown;
}

const char* image_format_name(image_format f) {
    switch (f) {
        case image_format::png:
            return "PNG";
        case image_format::jpeg:
            return "JPEG";
        case image_format::bmp:
            return "BMP";
        case image_format::gif:
            return "GIF";
        default:
            return "image";
    }
}

std::string mask_read_rule_text(const mask_read_info& info) {
    std::string s = image_format_name(info.format);
    if (info.lossy) s += " (lossy)";
    s += ": foreground is ";
    if (!info.labels.empty()) {
        s += info.labels.size() == 1 ? "value " : "values ";
        for (size_t i = 0; i < info.labels.size(); ++i) s += (i ? ", " : "") + std::to_string(info.labels[i]);
    } else if (info.threshold <= 1) {
        s += "any non-zero value (> 0)";
    } else {
        s += "grey >= " + std::to_string(info.threshold);
        if (info.sixteen_bit) s += " (16-bit: value >= " + std::to_string(info.threshold * 257) + ")";
    }
    return s;
}

result<mask> image_decode_mask(const uint8_t* bytes, size_t size, const mask_read_rule& rule,
                               mask_read_info* info) {
    mask_read_info how;
    how.format = image_sniff(bytes, size);
    how.lossy = image_format_lossy(how.format);
    if (rule.threshold < 0 || rule.threshold > 255)
        return make_error(errc::invalid_argument,
                          "the mask threshold must be 1..255 (or 0 for the format's rule), got " +
                              std::to_string(rule.threshold));
    int w = 0, h = 0, c = 0;
    if (size > size_t(INT32_MAX)) return decode_error();
    if (status s = jpeg_tables_check(bytes, size); !s) return s.error();
    if (!stbi_info_from_memory(bytes, int(size), &w, &h, &c)) return decode_error();
    if (rule.max_pixels > 0 && int64_t(w) * int64_t(h) > rule.max_pixels)
        return make_error(errc::invalid_argument, "the mask image is " + std::to_string(w) + "x" +
                                                      std::to_string(h) + ", more than the limit of " +
                                                      std::to_string(rule.max_pixels) + " pixels");
    how.channels = c;
    how.sixteen_bit = stbi_is_16_bit_from_memory(bytes, int(size)) != 0;
    const bool by_label = !rule.labels.empty();
    if (by_label) {
        if (how.lossy)
            return make_error(
                errc::invalid_argument,
                std::string("label values cannot be read from a ") + image_format_name(how.format) +
                    " file: lossy compression changes them near every edge (save the label map as "
                    "PNG, or pass a threshold instead)");
        const int top = how.sixteen_bit ? 65535 : 255;
        for (int v : rule.labels)
            if (v < 0 || v > top)
                return make_error(errc::invalid_argument,
                                  "label value " + std::to_string(v) + " is outside 0.." +
                                      std::to_string(top) + " for this " +
                                      (how.sixteen_bit ? "16-bit" : "8-bit") + " file");
        how.labels = rule.labels;
    } else {
        how.threshold = rule.threshold > 0 ? rule.threshold : how.lossy ? lossy_mask_threshold : 1;
    }
    // Only now decode the pixels; labels need the file's own channels (to check R = G = B).
    const int want = by_label ? 0 : 1;
    int got = 0;
    void* px = how.sixteen_bit
                   ? static_cast<void*>(stbi_load_16_from_memory(bytes, int(size), &w, &h, &got, want))
                   : static_cast<void*>(stbi_load_from_memory(bytes, int(size), &w, &h, &got, want));
    if (!px) return decode_error();
    mask m(w, h);
    const bool grey = how.sixteen_bit ? fill_mask(static_cast<const stbi_us*>(px), want ? want : got, how, m)
                                      : fill_mask(static_cast<const stbi_uc*>(px), want ? want : got, how, m);
    stbi_image_free(px);
    if (!grey)
        return make_error(errc::invalid_argument,
                          "label values need a grey image (one value per pixel), and this one is in colour "
                          "(a palette PNG is read as its colours, not its indices): save the label map as "
                          "8- or 16-bit grey");
    if (info) *info = std::move(how);
    return m;
}

result<rgb_image> image_decode_rgb(const uint8_t* bytes, size_t size, int64_t max_pixels) {
    if (size > size_t(INT32_MAX)) return decode_error();
    if (status s = jpeg_tables_check(bytes, size); !s) return s.error();
    int w = 0, h = 0, c = 0;
    if (!stbi_info_from_memory(bytes, int(size), &w, &h, &c)) return decode_error();
    if (max_pixels > 0 && int64_t(w) * h > max_pixels)
        return make_error(errc::invalid_argument, "image is " + std::to_string(w) + "x" + std::to_string(h) +
                                                      ", larger than the limit of " + std::to_string(max_pixels) +
                                                      " pixels");
    stbi_uc* px = stbi_load_from_memory(bytes, int(size), &w, &h, &c, 3);
    if (!px) return decode_error();
    rgb_image img;
    img.width = w;
    img.height = h;
    img.pixels.assign(px, px + size_t(w) * size_t(h) * 3);
    stbi_image_free(px);
    return img;
}

result<heatmap> image_decode_heatmap(const uint8_t* bytes, size_t size) {
    if (size > size_t(INT32_MAX)) return decode_error();
    if (status s = jpeg_tables_check(bytes, size); !s) return s.error();
    int w = 0, h = 0, c = 0;
    heatmap hm;
    if (stbi_is_16_bit_from_memory(bytes, int(size))) {
        stbi_us* px = stbi_load_16_from_memory(bytes, int(size), &w, &h, &c, 1);
        if (!px) return decode_error();
        hm.width = w;
        hm.height = h;
        hm.values.resize(size_t(w) * h);
        for (size_t i = 0; i < hm.values.size(); ++i) hm.values[i] = px[i] * (255.0 / 65535.0);
        stbi_image_free(px);
        return hm;
    }
    stbi_uc* px = stbi_load_from_memory(bytes, int(size), &w, &h, &c, 1);
    if (!px) return decode_error();
    hm.width = w;
    hm.height = h;
    hm.values.resize(size_t(w) * h);
    for (size_t i = 0; i < hm.values.size(); ++i) hm.values[i] = px[i];
    stbi_image_free(px);
    return hm;
}

std::vector<uint8_t> png_encode_mask(mask_view m) {
    std::vector<uint8_t> grey(size_t(m.width) * m.height);
    for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x) grey[size_t(y) * m.width + x] = m.at(x, y) ? 255 : 0;
    std::vector<uint8_t> out;
    stbi_write_png_to_func(append_bytes, &out, m.width, m.height, 1, grey.data(), m.width);
    return out;
}

std::vector<uint8_t> png_encode_rgb(const uint8_t* rgb, int width, int height) {
    std::vector<uint8_t> out;
    stbi_write_png_to_func(append_bytes, &out, width, height, 3, rgb, width * 3);
    return out;
}

}  // namespace aff
