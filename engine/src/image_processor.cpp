#include "aff/image_processor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "json_util.h"

namespace aff {

namespace {

using detail::json;

error config_error(errc code, const std::string& file, const std::string& field, std::string message) {
    error e = make_error(code, std::move(message), field);
    e.file = file;
    return e;
}

status read_bool(const json& j, const char* key, const std::string& file, bool& out) {
    auto it = j.find(key);
    if (it == j.end() || it->is_null()) return ok();
    if (!it->is_boolean())
        return config_error(errc::wrong_type, file, key,
                            std::string("must be true or false, got ") + detail::type_name(*it));
    out = it->get<bool>();
    return ok();
}

// An integer (or an integral float, as some files write 12845056.0); absent or null keeps `out`.
status read_int64(const json& j, const char* key, const std::string& file, const std::string& field,
                  int64_t& out, bool& present) {
    present = false;
    auto it = j.find(key);
    if (it == j.end() || it->is_null()) return ok();
    if (it->is_number_integer()) {
        out = it->get<int64_t>();
    } else if (it->is_number_float() && std::isfinite(it->get<double>()) &&
               it->get<double>() == std::floor(it->get<double>()) && std::fabs(it->get<double>()) < 9e15) {
        out = int64_t(it->get<double>());
    } else {
        return config_error(
            errc::wrong_type, file, field,
            std::string("must be an integer, got ") + detail::type_name(*it) + " " + it->dump());
    }
    present = true;
    return ok();
}

status read_positive_int(const json& j, const char* key, const std::string& file, int& out) {
    int64_t v = out;
    bool present = false;
    status s = read_int64(j, key, file, key, v, present);
    if (!s) return s;
    if (!present) return ok();
    if (v <= 0 || v > 4096)
        return config_error(errc::invalid_argument, file, key,
                            "must be a positive integer (at most 4096), got " + std::to_string(v));
    out = int(v);
    return ok();
}

// A float or a list of three floats (one per channel).
status read_channels(const json& j, const char* key, const std::string& file, std::array<double, 3>& out,
                     bool nonzero) {
    auto it = j.find(key);
    if (it == j.end() || it->is_null()) return ok();
    std::array<double, 3> v{};
    if (it->is_number()) {
        v.fill(it->get<double>());
    } else if (it->is_array()) {
        if (it->size() != 3)
            return config_error(
                errc::invalid_argument, file, key,
                "needs 3 values (one per RGB channel) or one number, got " + std::to_string(it->size()));
        for (size_t i = 0; i < 3; ++i) {
            const json& e = (*it)[i];
            if (!e.is_number())
                return config_error(errc::wrong_type, file, detail::index_path(key, i),
                                    std::string("must be a number, got ") + detail::type_name(e));
            v[i] = e.get<double>();
        }
    } else {
        return config_error(
            errc::wrong_type, file, key,
            std::string("must be a number or a list of 3 numbers, got ") + detail::type_name(*it));
    }
    for (size_t i = 0; i < 3; ++i) {
        const std::string field = it->is_array() ? detail::index_path(key, i) : std::string(key);
        if (!std::isfinite(v[i])) return config_error(errc::invalid_argument, file, field, "must be finite");
        if (nonzero && float(v[i]) == 0.0f)
            return config_error(errc::invalid_argument, file, field,
                                "must not be 0 (it divides the pixel values)");
    }
    out = v;
    return ok();
}

}  // namespace

result<qwen_image_config> qwen_image_config_parse(std::string_view text, const std::string& file) {
    json j;
    status ps = detail::json_parse(text, j);
    if (!ps) {
        // A byte offset into a multi-line file: report it as line:column.
        error e = ps.error();
        e.file = file;
        if (e.column >= 0 && e.line == 0) {
            const size_t at = std::min(size_t(e.column), text.size());
            const size_t nl = text.substr(0, at).rfind('\n');
            e.line = 1;
            for (size_t i = 0; i < at; ++i) e.line += text[i] == '\n';
            e.column = nl == std::string_view::npos ? int64_t(at) : int64_t(at - nl - 1);
        }
        return e;
    }
    if (!j.is_object())
        return config_error(
            errc::wrong_type, file, "",
            std::string("preprocessor_config.json must hold a JSON object, got ") + detail::type_name(j));
    qwen_image_config c;
    for (auto [key, ptr] : {std::pair<const char*, bool*>{"do_resize", &c.do_resize},
                            {"do_rescale", &c.do_rescale},
                            {"do_normalize", &c.do_normalize},
                            {"do_convert_rgb", &c.do_convert_rgb}}) {
        status s = read_bool(j, key, file, *ptr);
        if (!s) return s.error();
    }
    if (auto it = j.find("image_processor_type"); it != j.end() && it->is_string())
        c.processor_type = it->get<std::string>();
    for (auto [key, ptr] : {std::pair<const char*, int*>{"patch_size", &c.patch_size},
                            {"temporal_patch_size", &c.temporal_patch_size},
                            {"merge_size", &c.merge_size}}) {
        status s = read_positive_int(j, key, file, *ptr);
        if (!s) return s.error();
    }
    if (auto it = j.find("resample"); it != j.end() && !it->is_null()) {
        if (!it->is_number_integer())
            return config_error(
                errc::wrong_type, file, "resample",
                std::string("must be Pillow's filter number (0..5), got ") + detail::type_name(*it));
        result<resample_filter> f = resample_filter_from_pil(it->get<int>());
        if (!f) return config_error(errc::invalid_argument, file, "resample", f.error().message);
        c.resample = *f;
    }
    if (auto it = j.find("rescale_factor"); it != j.end() && !it->is_null()) {
        if (!it->is_number() || !std::isfinite(it->get<double>()))
            return config_error(errc::wrong_type, file, "rescale_factor",
                                std::string("must be a finite number, got ") + detail::type_name(*it));
        c.rescale_factor = it->get<double>();
    }
    {
        status s = read_channels(j, "image_mean", file, c.image_mean, false);
        if (!s) return s.error();
        s = read_channels(j, "image_std", file, c.image_std, true);
        if (!s) return s.error();
    }
    // Pixel limits: "size" first, then the top-level min_pixels / max_pixels override it (as
    // Qwen2VLImageProcessor.__init__ and preprocess() do).
    if (auto it = j.find("size"); it != j.end() && !it->is_null()) {
        if (!it->is_object())
            return config_error(errc::wrong_type, file, "size",
                                std::string("must be an object {\"shortest_edge\", \"longest_edge\"}, got ") +
                                    detail::type_name(*it));
        const bool edges = it->contains("shortest_edge") || it->contains("longest_edge");
        const char* lo = edges ? "shortest_edge" : "min_pixels";
        const char* hi = edges ? "longest_edge" : "max_pixels";
        if (!it->contains(lo) || !it->contains(hi))
            return config_error(errc::missing_field, file, "size",
                                "must contain 'shortest_edge' and 'longest_edge' (pixel counts)");
        bool present = false;
        status s = read_int64(*it, lo, file, std::string("size.") + lo, c.min_pixels, present);
        if (!s) return s.error();
        s = read_int64(*it, hi, file, std::string("size.") + hi, c.max_pixels, present);
        if (!s) return s.error();
    }
    bool present = false;
    status s = read_int64(j, "min_pixels", file, "min_pixels", c.min_pixels, present);
    if (!s) return s.error();
    s = read_int64(j, "max_pixels", file, "max_pixels", c.max_pixels, present);
    if (!s) return s.error();
    if (c.min_pixels <= 0)
        return config_error(errc::invalid_argument, file, "min_pixels",
                            "must be positive, got " + std::to_string(c.min_pixels));
    if (c.max_pixels < c.min_pixels)
        return config_error(errc::invalid_argument, file, "max_pixels",
                            "must be at least min_pixels (" + std::to_string(c.min_pixels) + "), got " +
                                std::to_string(c.max_pixels));
    return c;
}

result<extent> qwen_smart_resize(int height, int width, int factor, int64_t min_pixels, int64_t max_pixels) {
    // ref: transformers image_processing_qwen2_vl.py smart_resize (Python floats are IEEE doubles; round()
    // is half-to-even, which std::nearbyint gives in the default rounding mode).
    if (factor <= 0 || min_pixels <= 0 || max_pixels < min_pixels)
        return make_error(errc::invalid_argument,
                          "smart_resize needs factor > 0 and 0 < min_pixels <= max_pixels, got factor " +
                              std::to_string(factor) + ", min_pixels " + std::to_string(min_pixels) +
                              ", max_pixels " + std::to_string(max_pixels),
                          "size");
    if (height < factor || width < factor)
        return make_error(errc::invalid_argument,
                          "height:" + std::to_string(height) + " or width:" + std::to_string(width) +
                              " must be larger than factor:" + std::to_string(factor) +
                              " (the image is too small for the processor; enlarge it first)",
                          "image");
    const double h = height, w = width, f = factor;
    const double aspect = std::max(h, w) / std::min(h, w);
    if (aspect > 200)
        return make_error(errc::invalid_argument,
                          "absolute aspect ratio must be smaller than 200, got " + std::to_string(aspect) +
                              " (" + std::to_string(width) + "x" + std::to_string(height) +
                              "; crop the image)",
                          "image");
    double h_bar = std::nearbyint(h / f) * f;
    double w_bar = std::nearbyint(w / f) * f;
    if (h_bar * w_bar > double(max_pixels)) {
        const double beta = std::sqrt((h * w) / double(max_pixels));
        h_bar = std::floor(h / beta / f) * f;
        w_bar = std::floor(w / beta / f) * f;
    } else if (h_bar * w_bar < double(min_pixels)) {
        const double beta = std::sqrt(double(min_pixels) / (h * w));
        h_bar = std::ceil(h * beta / f) * f;
        w_bar = std::ceil(w * beta / f) * f;
    }
    if (h_bar < f || w_bar < f || h_bar > 1e9 || w_bar > 1e9)
        return make_error(errc::invalid_argument,
                          "smart_resize of " + std::to_string(width) + "x" + std::to_string(height) +
                              " gives " + std::to_string(int64_t(w_bar)) + "x" +
                              std::to_string(int64_t(h_bar)) + ", which has a side below the factor " +
                              std::to_string(factor) +
                              " or is too large; raise max_pixels or change the aspect ratio",
                          "size");
    return extent{int(w_bar), int(h_bar)};
}

result<extent> qwen_smart_resize(int height, int width, const qwen_image_config& cfg) {
    return qwen_smart_resize(height, width, cfg.factor(), cfg.min_pixels, cfg.max_pixels);
}

std::vector<float> qwen_image_value_table(const qwen_image_config& cfg) {
    std::vector<float> t(3 * 256);
    for (int c = 0; c < 3; ++c) {
        // ref: image_transforms.normalize: mean and std become arrays of the image's dtype (float32).
        const float mean = float(cfg.image_mean[size_t(c)]);
        const float stdv = float(cfg.image_std[size_t(c)]);
        for (int b = 0; b < 256; ++b) {
            // ref: image_transforms.rescale: image.astype(float64) * scale, then .astype(float32).
            float v = cfg.do_rescale ? float(double(b) * cfg.rescale_factor) : float(b);
            if (cfg.do_normalize) {
                const float d = v - mean;  // float32 - float32, rounded to float32
                v = d / stdv;
            }
            t[size_t(c) * 256 + size_t(b)] = v;
        }
    }
    return t;
}

result<qwen_pixel_values> qwen_image_preprocess(const rgb_image& img, const qwen_image_config& cfg) {
    if (img.width <= 0 || img.height <= 0 || img.pixels.size() != size_t(img.width) * size_t(img.height) * 3)
        return make_error(errc::invalid_argument,
                          "the image is empty or its pixel buffer does not hold width*height*3 bytes",
                          "image");
    const int factor = cfg.factor();
    extent target{img.width, img.height};
    if (cfg.do_resize) {
        result<extent> s = qwen_smart_resize(img.height, img.width, cfg);
        if (!s) return s.error();
        target = *s;
    } else if (img.width % factor != 0 || img.height % factor != 0) {
        return make_error(errc::invalid_argument,
                          "do_resize is false but the image is " + std::to_string(img.width) + "x" +
                              std::to_string(img.height) + ", not a multiple of patch_size * merge_size = " +
                              std::to_string(factor) + " on both sides; resize it first or set do_resize",
                          "do_resize");
    }
    rgb_image resized;
    const rgb_image* use = &img;
    if (!(target == extent{img.width, img.height})) {
        resized = rgb_resize_pil(img, target, cfg.resample);
        use = &resized;
    }
    const std::vector<float> table = qwen_image_value_table(cfg);

    const int P = cfg.patch_size, M = cfg.merge_size, T = cfg.temporal_patch_size;
    qwen_pixel_values pv;
    pv.original = {img.width, img.height};
    pv.resized = target;
    pv.merge_size = M;
    pv.grid_t = 1;  // one frame, repeated to T frames: 1 temporal patch
    pv.grid_h = target.height / P;
    pv.grid_w = target.width / P;
    pv.rows = int64_t(pv.grid_t) * pv.grid_h * pv.grid_w;
    pv.cols = int64_t(3) * T * P * P;
    pv.data.resize(size_t(pv.rows) * size_t(pv.cols));
    const int W = target.width;
    const uint8_t* px = use->pixels.data();
    const int hblocks = pv.grid_h / M, wblocks = pv.grid_w / M;
    float* out = pv.data.data();
    // Rows (hb, wb, hi, wi); columns (c, t, py, px). The T frames are the same image.
    for (int hb = 0; hb < hblocks; ++hb)
        for (int wb = 0; wb < wblocks; ++wb)
            for (int hi = 0; hi < M; ++hi)
                for (int wi = 0; wi < M; ++wi) {
                    const int y0 = (hb * M + hi) * P, x0 = (wb * M + wi) * P;
                    for (int c = 0; c < 3; ++c) {
                        const float* lut = table.data() + size_t(c) * 256;
                        float* frame0 = out;
                        for (int py = 0; py < P; ++py) {
                            const uint8_t* row =
                                px + (size_t(y0 + py) * size_t(W) + size_t(x0)) * 3 + size_t(c);
                            for (int x = 0; x < P; ++x) *out++ = lut[row[size_t(x) * 3]];
                        }
                        for (int t = 1; t < T; ++t) {
                            std::copy(frame0, frame0 + size_t(P) * size_t(P), out);
                            out += size_t(P) * size_t(P);
                        }
                    }
                }
    assert(out == pv.data.data() + pv.data.size());
    return pv;
}

}  // namespace aff
