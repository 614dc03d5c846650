// preprocess.h - the Qwen2.5-VL image processor on files: an image file and a
// preprocessor_config.json (or a model folder holding one) in, pixel_values as .npy out. The work of
// `affordance preprocess`, as a library function (no printing) that the model commands reuse.
//
//   aff::native::preprocess_request rq;
//   rq.image = "cup.png"; rq.model_dir = "models/Qwen2.5-VL-7B-Instruct"; rq.out = "pv.npy";
//   aff::result<aff::native::preprocess_result> r = aff::native::preprocess_run(rq);
//   // r->pixels (aff::qwen_pixel_values), r->config_file, r->config; pv.npy: float32 [rows, 1176]
//
// Files written (atomically, .npy format 1.0, native/io/npy.h): `out` float32 [rows, cols] (the
// processor's pixel_values), `grid_out` int64 [1, 3] (image_grid_thw), `resized_out` the resized RGB
// image as PNG (what the vision tower sees before rescale/normalise). Empty paths are not written.
#pragma once

#include <string>

#include "aff/image_processor.h"
#include "aff/status.h"

namespace aff::native {

// Loads and parses a preprocessor_config.json; errors name the file (and the field).
result<qwen_image_config> qwen_image_config_load(const std::string& path);
// `model_dir`/preprocessor_config.json; a folder without one is an error that says so.
result<qwen_image_config> qwen_image_config_load_model(const std::string& model_dir,
                                                       std::string* file_used = nullptr);

// Reads and decodes an image file to RGB (PNG, JPEG, BMP, ... through stb_image); errors name the file.
result<rgb_image> rgb_image_load(const std::string& path);

struct preprocess_request {
    std::string image;        // required
    std::string config;       // a preprocessor_config.json; or
    std::string model_dir;    // a model folder holding one; neither: Qwen2VLImageProcessor's defaults
    std::string out;          // pixel_values .npy ("" = not written)
    std::string grid_out;     // image_grid_thw .npy ("" = not written)
    std::string resized_out;  // the resized image as PNG ("" = not written)
};

struct preprocess_result {
    qwen_image_config config;
    std::string config_file;  // "" when the defaults were used
    qwen_pixel_values pixels;
};

result<preprocess_result> preprocess_run(const preprocess_request& rq);

}  // namespace aff::native
