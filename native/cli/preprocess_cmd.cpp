// `affordance preprocess`: Qwen2.5-VL's image processor on one image (tasks/preprocess.h).
//
//   affordance preprocess --image IMG [--config preprocessor_config.json | --model DIR]
//                         [--out pixel_values.npy] [--grid-out grid_thw.npy] [--resized-out r.png] [--json]
//
// Prints the original and resized sizes, image_grid_thw and the number of image tokens; --json prints
// one JSON object instead (docs/reasoner.md "Image processor").
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "tasks/preprocess.h"

namespace aff::cli {

void preprocess_register(CLI::App& app, int& exit_code) {
    auto rq = std::make_shared<native::preprocess_request>();
    auto as_json = std::make_shared<bool>(false);
    CLI::App* c = app.add_subcommand("preprocess",
                                     "Qwen2.5-VL image processor: an image -> pixel_values (.npy) and "
                                     "image_grid_thw, as transformers computes them");
    c->add_option("--image", rq->image, "Image file (PNG, JPEG, BMP, ...)")->required();
    c->add_option("--config", rq->config,
                  "preprocessor_config.json (default: Qwen2VLImageProcessor's defaults)");
    c->add_option("--model", rq->model_dir, "Model folder holding preprocessor_config.json");
    c->add_option("--out", rq->out, "Write pixel_values as float32 .npy [patches, 3*T*P*P]");
    c->add_option("--grid-out", rq->grid_out, "Write image_grid_thw as int64 .npy [1, 3]");
    c->add_option("--resized-out", rq->resized_out,
                  "Write the resized image (before rescale/normalise) as PNG");
    c->add_flag("--json", *as_json, "Print one JSON object");
    c->callback([rq, as_json, &exit_code] {
        result<native::preprocess_result> r = native::preprocess_run(*rq);
        if (!r) {
            std::fprintf(stderr, "error: %s\n", error_string(r.error()).c_str());
            exit_code = 1;
            return;
        }
        const qwen_pixel_values& pv = r->pixels;
        const qwen_image_config& cfg = r->config;
        if (*as_json) {
            nlohmann::ordered_json j;
            j["image"] = rq->image;
            j["config"] = r->config_file.empty() ? nlohmann::ordered_json(nullptr)
                                                 : nlohmann::ordered_json(r->config_file);
            j["original"] = {{"width", pv.original.width}, {"height", pv.original.height}};
            j["resized"] = {{"width", pv.resized.width}, {"height", pv.resized.height}};
            j["resample"] = resample_filter_name(cfg.resample);
            j["image_grid_thw"] = {pv.grid_t, pv.grid_h, pv.grid_w};
            j["pixel_values"] = {{"rows", pv.rows},
                                 {"cols", pv.cols},
                                 {"dtype", "float32"},
                                 {"file", rq->out.empty() ? nlohmann::ordered_json(nullptr)
                                                          : nlohmann::ordered_json(rq->out)}};
            j["tokens"] = pv.tokens();
            j["min_pixels"] = cfg.min_pixels;
            j["max_pixels"] = cfg.max_pixels;
            std::printf("%s\n", j.dump().c_str());
        } else {
            std::printf("affordance preprocess: %s (%s)\n", rq->image.c_str(),
                        r->config_file.empty() ? "Qwen2VLImageProcessor defaults" : r->config_file.c_str());
            std::printf("  original      %d x %d\n", pv.original.width, pv.original.height);
            std::printf("  resized       %d x %d (%s%s)\n", pv.resized.width, pv.resized.height,
                        resample_filter_name(cfg.resample),
                        pv.resized == pv.original ? ", unchanged: no resampling" : "");
            std::printf("  grid_thw      %d %d %d\n", pv.grid_t, pv.grid_h, pv.grid_w);
            std::printf("  pixel_values  %lld x %lld float32%s%s\n", (long long)pv.rows, (long long)pv.cols,
                        rq->out.empty() ? "" : " -> ", rq->out.c_str());
            std::printf("  image tokens  %lld\n", (long long)pv.tokens());
        }
        exit_code = 0;
    });
}

}  // namespace aff::cli
