// `affordance mask to-rle | to-png | info`: getting masks in and out of COCO RLE.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "aff/dataset.h"
#include "aff/image.h"
#include "aff/rle.h"
#include "cli/commands.h"
#include "io/files.h"
#include "io/mask_file.h"

namespace aff::cli {

namespace {

nlohmann::ordered_json num(double v) {
    if (v == double(int64_t(v))) return int64_t(v);
    return v;
}

void print_error(const error& e) { std::fprintf(stderr, "error: %s\n", error_string(e).c_str()); }

// A mask image under the one rule of aff/image.h (> 0 for PNG label images, >= 128 for JPEG, or the
// user's --threshold / --label); a lossy file gets a note on stderr saying the rule it was read with.
result<mask> load_png(const std::string& path, const mask_read_rule& rule = {}) {
    native::mask_file_tally tally;
    result<mask> m = native::mask_file_read(path, rule, &tally);
    if (m && tally.any_lossy()) std::fprintf(stderr, "note: %s\n", tally.note().c_str());
    return m;
}

// --threshold T / --label V of the commands that read a mask image.
void add_rule_options(CLI::App* c, const std::shared_ptr<mask_read_rule>& rule,
                      const std::shared_ptr<int>& label) {
    c->add_option(
         "--threshold", rule->threshold,
         "Foreground is grey >= T (1-255). Default: any non-zero value for PNG/BMP/GIF (label images), "
         "grey >= 128 for JPEG (lossy compression leaves noise around the edges)")
        ->check(CLI::Range(1, 255));
    c->add_option("--label", *label, "A label map: foreground is value V only (8- or 16-bit grey)")
        ->check(CLI::Range(0, 65535));
}

// --rle takes a file holding one RLE object, or the JSON text itself.
result<rle> load_rle(const std::string& arg) {
    std::string text = arg, where;
    if (arg.empty() || arg[0] != '{') {
        result<std::string> t = native::file_read(arg);
        if (!t) return t.error();
        text = *t;
        where = arg;
    }
    result<rle> r = rle_parse_json(text);
    if (!r) {
        error e = r.error();
        e.file = where.empty() ? "--rle" : where;
        return e;
    }
    return r;
}

}  // namespace

void mask_register(CLI::App& app, int& exit_code) {
    CLI::App* m = app.add_subcommand("mask", "Convert and inspect masks (PNG <-> COCO RLE)");
    m->require_subcommand(1);

    auto png = std::make_shared<std::string>();
    auto uncompressed = std::make_shared<bool>(false);
    auto rule = std::make_shared<mask_read_rule>();
    auto label = std::make_shared<int>(-1);
    CLI::App* to_rle = m->add_subcommand(
        "to-rle",
        "Print a mask image as a COCO RLE object (PNG: any non-zero pixel is foreground; JPEG: grey >= 128)");
    to_rle->add_option("png", *png, "Mask image (PNG, or any format stb_image reads)")->required();
    add_rule_options(to_rle, rule, label);
    to_rle->add_flag("--uncompressed", *uncompressed, "Write counts as a list of integers instead of the compressed string");
    to_rle->callback([png, uncompressed, rule, label, &exit_code] {
        if (*label >= 0) rule->labels = {*label};
        result<mask> mk = load_png(*png, *rule);
        if (!mk) {
            print_error(mk.error());
            exit_code = 1;
            return;
        }
        rle r = rle_encode(mk->view());
        if (*uncompressed) {
            nlohmann::ordered_json j;
            j["size"] = {r.height, r.width};
            j["counts"] = r.counts;
            std::printf("%s\n", j.dump().c_str());
        } else {
            std::printf("%s\n", rle_to_json(r).c_str());
        }
        exit_code = 0;
    });

    auto rle_arg = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    CLI::App* to_png = m->add_subcommand("to-png", "Write a COCO RLE object as an 8-bit PNG (foreground 255)");
    to_png->add_option("--rle", *rle_arg, "A file holding one RLE object, or the JSON text itself")->required();
    to_png->add_option("--out", *out, "PNG file to write")->required();
    to_png->callback([rle_arg, out, &exit_code] {
        result<rle> r = load_rle(*rle_arg);
        if (!r) {
            print_error(r.error());
            exit_code = 1;
            return;
        }
        if (status st = rle_check_decodable(
                r->height, r->width,
                "the RLE of " + (rle_arg->empty() || (*rle_arg)[0] != '{' ? *rle_arg : std::string("--rle")));
            !st) {
            print_error(st.error());
            exit_code = 1;
            return;
        }
        mask mk = rle_to_mask(*r);
        std::vector<uint8_t> bytes = png_encode_mask(mk.view());
        status w = native::file_write_atomic(*out, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
        if (!w) {
            print_error(w.error());
            exit_code = 1;
            return;
        }
        exit_code = 0;
    });

    auto info_png = std::make_shared<std::string>();
    auto info_rle = std::make_shared<std::string>();
    CLI::App* info = m->add_subcommand("info", "Area, COCO bbox [x,y,w,h], inclusive box and representative points of a mask");
    info->add_option("png", *info_png, "Mask image");
    info->add_option("--rle", *info_rle, "A file holding one RLE object, or the JSON text itself");
    auto info_border = std::make_shared<std::string>("background");
    info->add_option("--point-border", *info_border,
                     "How the point (distance-transform peak) treats the image edge: background (default, as "
                     "`affordance derive`: outside the image counts as background) or image-edge (only "
                     "background pixels inside the image count)")
        ->check(CLI::IsMember({"background", "image-edge"}));
    add_rule_options(info, rule, label);
    info->callback([info_png, info_rle, info_border, rule, label, &exit_code] {
        if (*label >= 0) rule->labels = {*label};
        if (info_png->empty() == info_rle->empty()) {
            std::fprintf(stderr, "error: give either a PNG path or --rle (exactly one)\n");
            exit_code = 2;
            return;
        }
        rle r;
        if (!info_png->empty()) {
            result<mask> mk = load_png(*info_png, *rule);
            if (!mk) {
                print_error(mk.error());
                exit_code = 1;
                return;
            }
            r = rle_encode(mk->view());
        } else {
            result<rle> x = load_rle(*info_rle);
            if (!x) {
                print_error(x.error());
                exit_code = 1;
                return;
            }
            r = std::move(x.value());
        }
        nlohmann::ordered_json j;
        j["size"] = {r.height, r.width};
        j["area"] = rle_area(r);
        coco_bbox bb = rle_bbox(r);
        j["bbox"] = {num(bb.x), num(bb.y), num(bb.w), num(bb.h)};
        box b;
        if (rle_box(r, b)) {
            j["box"] = {num(b.x1), num(b.y1), num(b.x2), num(b.y2)};
            // both computed on the box grown by one pixel, never decoding the whole mask
            const point_border border =
                *info_border == "image-edge" ? point_border::image_edge : point_border::background;
            result<std::optional<point>> p = rle_point(r, point_method::distance_peak, border);
            result<std::optional<point>> c = p ? rle_point(r, point_method::centroid, border) : p;
            if (!p || !c) {
                error e = (!p ? p : c).error();
                e.file = info_png->empty()
                             ? (info_rle->empty() || (*info_rle)[0] != '{' ? *info_rle : "--rle")
                             : *info_png;
                e.message = "cannot compute the point: " + e.message;
                print_error(e);
                exit_code = 1;
                return;
            }
            j["point"] = {num((*p)->x), num((*p)->y)};
            j["centroid"] = {num((*c)->x), num((*c)->y)};
        } else {
            j["box"] = nullptr;
            j["point"] = nullptr;
            j["centroid"] = nullptr;
        }
        j["runs"] = r.counts.size();
        std::printf("%s\n", j.dump().c_str());
        exit_code = 0;
    });
}

}  // namespace aff::cli
