#include "tasks/preprocess.h"

#include "aff/image.h"
#include "aff/resample.h"
#include "io/files.h"
#include "io/npy.h"

namespace aff::native {

result<qwen_image_config> qwen_image_config_load(const std::string& path) {
    result<std::string> text = file_read(path);
    if (!text) return text.error();
    return qwen_image_config_parse(*text, path);
}

result<qwen_image_config> qwen_image_config_load_model(const std::string& model_dir, std::string* file_used) {
    const std::string path = path_join(model_dir, "preprocessor_config.json");
    if (!file_exists(path)) {
        error e = make_error(errc::io_error,
                             dir_exists(model_dir)
                                 ? "the model folder has no preprocessor_config.json (pass --config FILE)"
                                 : "the model folder does not exist");
        e.file = dir_exists(model_dir) ? path : model_dir;
        return e;
    }
    if (file_used) *file_used = path;
    return qwen_image_config_load(path);
}

result<rgb_image> rgb_image_load(const std::string& path) {
    result<std::string> bytes = file_read(path);
    if (!bytes) return bytes.error();
    result<rgb_image> im =
        image_decode_rgb(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), 1'000'000'000);
    if (!im) {
        error e = im.error();
        e.file = path;
        e.message = "cannot decode the image: " + e.message;
        return e;
    }
    return im;
}

result<preprocess_result> preprocess_run(const preprocess_request& rq) {
    preprocess_result r;
    if (!rq.config.empty() && !rq.model_dir.empty())
        return make_error(errc::invalid_argument, "give --config or --model, not both", "config");
    if (!rq.config.empty()) {
        result<qwen_image_config> c = qwen_image_config_load(rq.config);
        if (!c) return c.error();
        r.config = std::move(*c);
        r.config_file = rq.config;
    } else if (!rq.model_dir.empty()) {
        result<qwen_image_config> c = qwen_image_config_load_model(rq.model_dir, &r.config_file);
        if (!c) return c.error();
        r.config = std::move(*c);
    }
    result<rgb_image> img = rgb_image_load(rq.image);
    if (!img) return img.error();
    result<qwen_pixel_values> pv = qwen_image_preprocess(*img, r.config);
    if (!pv) {
        error e = pv.error();
        if (e.file.empty()) e.file = rq.image;
        return e;
    }
    r.pixels = std::move(*pv);
    if (!rq.out.empty()) {
        status s = npy_write_f32(rq.out, r.pixels.data.data(), {r.pixels.rows, r.pixels.cols});
        if (!s) return s.error();
    }
    if (!rq.grid_out.empty()) {
        const int64_t thw[3] = {r.pixels.grid_t, r.pixels.grid_h, r.pixels.grid_w};
        status s = npy_write_i64(rq.grid_out, thw, {1, 3});
        if (!s) return s.error();
    }
    if (!rq.resized_out.empty()) {
        const rgb_image resized = rgb_resize_pil(*img, r.pixels.resized, r.config.resample);
        const std::vector<uint8_t> png = png_encode_rgb(resized.pixels.data(), resized.width, resized.height);
        status s = file_write_atomic(rq.resized_out,
                                     std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
        if (!s) return s.error();
    }
    return r;
}

}  // namespace aff::native
