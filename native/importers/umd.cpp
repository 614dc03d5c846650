// `affordance import --from umd`: the UMD part affordance dataset (Myers et al. 2015), Affordance-R1's
// out-of-distribution test.
//
// Layout: per-frame files `<object>_<nn>_<frame>_rgb.jpg` next to `<object>_<nn>_<frame>_label.mat`
// (usually in tools/<object>_<nn>/), the .mat holding `gt_label`: an H x W uint8 image of affordance
// ids 1 grasp, 2 cut, 3 scoop, 4 contain, 5 pound, 6 support, 7 wrap-grasp (0 background). One sample per
// id present; its mask is the pixels with that id. Only one frame in three is annotated; the paper
// tests on a tenth of those (ref: affordance-r1.md section 8: 1,922 test images), which
// --umd-paper-sampling reproduces by keeping frames with index % 30 == 1. The .mat files are read
// with the engine's MAT-file reader (aff/matfile.h); `_label_rank.mat` files are not labels and are
// ignored.
#include <array>
#include <cctype>
#include <nlohmann/json.hpp>

#include "aff/matfile.h"
#include "aff/rle.h"
#include "importers/importer.h"
#include "importers/walk.h"
#include "io/files.h"

namespace aff::native {

namespace {

constexpr std::array<const char*, 8> umd_affordances = {"",        "grasp", "cut",     "scoop",
                                                        "contain", "pound", "support", "wrap-grasp"};

// "<object>_<nn>_<frame>" -> object, instance, frame; false when the name does not have that shape.
bool parse_stem(const std::string& stem, std::string& object, std::string& instance, long& frame) {
    const size_t b = stem.rfind('_');
    if (b == std::string::npos || b + 1 >= stem.size()) return false;
    const size_t a = stem.rfind('_', b - 1);
    if (a == std::string::npos || a == 0 || a + 1 >= b) return false;
    auto digits = [](const std::string& s) {
        if (s.empty() || s.size() > 12) return false;
        for (char c : s)
            if (!std::isdigit(static_cast<unsigned char>(c))) return false;
        return true;
    };
    instance = stem.substr(a + 1, b - a - 1);
    const std::string f = stem.substr(b + 1);
    if (!digits(instance) || !digits(f)) return false;
    object = stem.substr(0, a);
    frame = std::stol(f);
    return true;
}

}  // namespace

status import_umd(const import_options& opt, dataset_writer& out, import_report& rep) {
    if (!dir_exists(opt.src)) {
        error e = make_error(errc::io_error,
                             "UMD folder not found (expected <object>_<nn>_<frame>_label.mat files)");
        e.file = opt.src;
        return e;
    }
    const std::vector<std::string> labels = walk::files_under(
        opt.src, [](const std::string& n) { return walk::ends_with(n, "_label.mat"); }, 6);
    if (labels.empty()) {
        error e = make_error(errc::io_error,
                             "no *_label.mat files under this folder: is it the UMD part affordance "
                             "dataset (tools/<object>_<nn>/<object>_<nn>_<frame>_label.mat)?");
        e.file = opt.src;
        return e;
    }
    int64_t annotated = 0, sampled_out = 0, unknown_ids = 0;  // unknown_ids: frames holding values > 7
    std::array<bool, 256> unknown_values{};
    std::string first_unknown;
    mat_parse_options mo;
    mo.only = "gt_label";
    for (const std::string& path : labels) {
        const std::string name = walk::file_name(path);
        const std::string stem = name.substr(0, name.size() - std::string("_label.mat").size());
        std::string object, instance;
        long frame = 0;
        if (!parse_stem(stem, object, instance, frame)) {
            ++rep.read;
            rep.skip(path, "file name is not <object>_<nn>_<frame>_label.mat (skipped)");
            continue;
        }
        ++annotated;
        if (opt.umd_paper_sampling && frame % 30 != 1) {
            ++sampled_out;
            ++rep.filtered;
            continue;
        }
        ++rep.read;
        const std::string dir = walk::parent(path);
        std::string image;
        for (const char* ext : {"_rgb.jpg", "_rgb.png", "_rgb.jpeg"})
            if (file_exists(path_join(dir, stem + ext))) {
                image = path_join(dir, stem + ext);
                break;
            }
        if (image.empty()) {
            rep.skip(path_join(dir, stem + "_rgb.jpg"), "image not found for " + name + " (skipped)");
            continue;
        }
        result<extent> size = walk::probe_image_file(image);
        if (!size) {
            rep.skip(image, "unreadable image: " + size.error().message + " (skipped)");
            continue;
        }
        result<std::string> bytes = file_read(path);
        if (!bytes) {
            rep.skip(path, bytes.error().message + " (skipped)");
            continue;
        }
        result<mat_file> mf = mat_parse(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), mo);
        if (!mf) {
            rep.skip(path, mf.error().message + " (skipped)");
            continue;
        }
        const mat_array* gt = mf->find("gt_label");
        if (!gt) {
            std::string names;
            for (const auto& a : mf->arrays) names += (names.empty() ? "" : ", ") + a.name;
            for (const auto& a : mf->skipped)
                if (a.name != "") names += (names.empty() ? "" : ", ") + a.name;
            rep.skip(path, "no variable 'gt_label' (the file has: " +
                               (names.empty() ? std::string("nothing") : names) + ") (skipped)");
            continue;
        }
        if (gt->dims.size() != 2) {
            rep.skip(path, "gt_label has " + std::to_string(gt->dims.size()) +
                               " dimensions; expected H x W (skipped)");
            continue;
        }
        const int h = int(gt->dims[0]), w = int(gt->dims[1]);
        if (w != size->width || h != size->height) {
            rep.skip(path, "gt_label is " + std::to_string(h) + " x " + std::to_string(w) + " (H x W) but " +
                               image + " is " + std::to_string(size->height) + " x " +
                               std::to_string(size->width) + " (skipped)");
            continue;
        }
        std::vector<uint8_t> ids;
        if (status s = mat_to_u8(*gt, ids); !s) {
            rep.skip(path, s.error().message + " (skipped)");
            continue;
        }
        std::array<int64_t, 256> hist{};
        for (uint8_t v : ids) ++hist[v];
        bool frame_has_unknown = false;
        for (int k = 8; k < 256; ++k)
            if (hist[size_t(k)]) {
                frame_has_unknown = true;
                unknown_values[size_t(k)] = true;
                if (first_unknown.empty()) first_unknown = path + " (id " + std::to_string(k) + ")";
            }
        if (frame_has_unknown) ++unknown_ids;  // frames, not values
        // gt_label is column-major H x W: exactly COCO RLE's order.
        std::vector<uint8_t> bin(ids.size());
        for (int k = 1; k <= 7; ++k) {
            if (!hist[size_t(k)]) continue;
            for (size_t i = 0; i < ids.size(); ++i) bin[i] = ids[i] == k ? 1 : 0;
            const std::string aff = umd_affordances[size_t(k)];
            sample s;
            s.id = stem + "/" + aff;
            s.width = w;
            s.height = h;
            s.instruction =
                "What part of the " + object + " should we interact with in order to " + aff + " it?";
            s.object = object;
            s.affordance = aff;
            s.split = opt.umd_paper_sampling ? "test" : "";
            mask_ref mr;
            mr.inline_rle = rle_encode_colmajor(bin.data(), h, w);
            s.gt_masks.push_back(std::move(mr));
            nlohmann::ordered_json extra;
            extra["affordance_id"] = k;
            extra["instance"] = instance;
            extra["frame"] = frame;
            s.extra_json = extra.dump();
            status a = out.add(std::move(s), image);
            if (!a) {
                if (a.error().code != errc::duplicate_id) return a;
                rep.skip(path, a.error().message + " (skipped)");
                continue;
            }
            ++rep.written;
        }
    }
    if (opt.umd_paper_sampling)
        rep.notes.push_back(opt.src + ": paper sampling kept " + std::to_string(annotated - sampled_out) +
                            " of " + std::to_string(annotated) + " annotated frames (frame index % 30 == 1)");
    if (unknown_ids > 0) {
        std::string values;
        int distinct = 0;
        for (int k = 8; k < 256; ++k)
            if (unknown_values[size_t(k)]) {
                if (++distinct <= 8) values += (values.empty() ? "" : ", ") + std::to_string(k);
            }
        if (distinct > 8) values += ", ...";
        rep.notes.push_back(opt.src + ": " + std::to_string(unknown_ids) +
                            " frame(s) hold label values above 7 (" + std::to_string(distinct) +
                            " distinct: " + values + "; not UMD affordance ids), ignored; first in " +
                            first_unknown);
    }
    rep.count("frames_with_unknown_labels", unknown_ids);
    return ok();
}

}  // namespace aff::native
