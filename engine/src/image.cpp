#include "aff/image.h"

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
void append_bytes(void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(ctx);
    const auto* p = static_cast<const uint8_t*>(data);
    v->insert(v->end(), p, p + size);
}
}  // namespace

result<extent> image_probe(const uint8_t* bytes, size_t size) {
    int w = 0, h = 0, c = 0;
    if (!stbi_info_from_memory(bytes, int(size), &w, &h, &c)) return decode_error();
    return extent{w, h};
}

result<mask> image_decode_mask(const uint8_t* bytes, size_t size) {
    int w = 0, h = 0, c = 0;
    if (stbi_is_16_bit_from_memory(bytes, int(size))) {
        // 16-bit label images often store foreground as 1 or an instance id: an 8-bit conversion
        // would round those to 0, so test the 16-bit values themselves.
        stbi_us* px16 = stbi_load_16_from_memory(bytes, int(size), &w, &h, &c, 1);
        if (!px16) return decode_error();
        mask m(w, h);
        const size_t n = size_t(w) * size_t(h);
        for (size_t i = 0; i < n; ++i) m.data()[i] = px16[i] ? 1 : 0;
        stbi_image_free(px16);
        return m;
    }
    stbi_uc* px = stbi_load_from_memory(bytes, int(size), &w, &h, &c, 1);
    if (!px) return decode_error();
    mask m(w, h);
    const size_t n = size_t(w) * size_t(h);
    for (size_t i = 0; i < n; ++i) m.data()[i] = px[i] ? 1 : 0;
    stbi_image_free(px);
    return m;
}

result<rgb_image> image_decode_rgb(const uint8_t* bytes, size_t size, int64_t max_pixels) {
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
