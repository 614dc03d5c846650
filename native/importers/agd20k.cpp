// `affordance import --from agd20k`: AGD20K (Luo et al.), the heat-map benchmark Affordance-R1 tests
// zero-shot on.
//
// Layout (ref: docs/reference/affordance-r1.md section 8): `<split>/egocentric/<action>/<object>/*.jpg`
// with the GT heat map of an image at the parallel path under `<split>/GT/`, `.jpg` -> `.png`
// (e.g. Seen/testset/egocentric/cut_with/knife/knife_000123.jpg -> Seen/testset/GT/cut_with/knife/
// knife_000123.png). Only the test splits have GT; images without one are skipped and counted.
// Each sample keeps the heat map (copied to heatmaps/, gt.heatmap) and a binary mask (heat map >=
// heatmap_threshold) for the mask metrics and `derive`. The instruction is Affordance-R1's zero-shot
// query with the action as written (underscores kept): ref: affordance-r1.md section 6.
#include <map>
#include <nlohmann/json.hpp>

#include "aff/heatmap.h"
#include "aff/image.h"
#include "aff/rle.h"
#include "importers/importer.h"
#include "importers/walk.h"
#include "io/files.h"

namespace aff::native {

namespace {

// "testset" -> "test", "trainset" -> "train"; other names as they are.
std::string split_name(const std::string& folder) {
    if (folder == "testset") return "test";
    if (folder == "trainset") return "train";
    return folder;
}

}  // namespace

status import_agd20k(const import_options& opt, dataset_writer& out, import_report& rep) {
    if (!dir_exists(opt.src)) {
        error e = make_error(errc::io_error,
                             "AGD20K folder not found (expected <split>/egocentric/<action>/<object>/*.jpg)");
        e.file = opt.src;
        return e;
    }
    if (opt.heatmap_threshold < 0 || opt.heatmap_threshold > 255)
        return make_error(errc::invalid_argument,
                          "--heatmap-threshold must be 0..255 (grey level of the GT heat map)",
                          "--heatmap-threshold");
    const std::vector<std::string> egos = walk::dirs_named(opt.src, "egocentric", 4);
    if (egos.empty()) {
        error e = make_error(errc::io_error,
                             "no egocentric/ folder under this folder: is it AGD20K (Seen/testset/egocentric/"
                             "<action>/<object>/*.jpg with Seen/testset/GT/...)?");
        e.file = opt.src;
        return e;
    }
    bool any_split = false;
    int64_t empty_masks = 0;
    for (const std::string& ego : egos) {
        const std::string split_dir = walk::parent(ego);
        const std::string split_folder = walk::file_name(walk::absolute(split_dir));
        const std::string split = split_name(split_folder);
        if (!opt.split.empty() && opt.split != split && opt.split != split_folder) continue;
        any_split = true;
        const std::string gt_root = path_join(split_dir, "GT");
        int64_t no_gt = 0;
        std::string first_no_gt;
        for (const std::string& action : walk::list(ego, true)) {
            const std::string adir = path_join(ego, action);
            for (const std::string& object : walk::list(adir, true)) {
                const std::string odir = path_join(adir, object);
                for (const std::string& name : walk::list(odir, false)) {
                    if (!walk::is_image_name(name)) continue;
                    ++rep.read;
                    const std::string image = path_join(odir, name);
                    const std::string stem = walk::stem(name);
                    const std::string gt_rel = action + "/" + object + "/" + stem + ".png";
                    const std::string gt = path_join(gt_root, gt_rel);
                    if (!file_exists(gt)) {
                        ++rep.skipped;
                        ++no_gt;
                        if (first_no_gt.empty()) first_no_gt = image;
                        continue;
                    }
                    result<extent> size = walk::probe_image_file(image);
                    if (!size) {
                        rep.skip(image, "unreadable image: " + size.error().message + " (skipped)");
                        continue;
                    }
                    result<std::string> bytes = file_read(gt);
                    if (!bytes) {
                        rep.skip(gt, bytes.error().message + " (skipped)");
                        continue;
                    }
                    result<heatmap> h =
                        image_decode_heatmap(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size());
                    if (!h) {
                        rep.skip(gt, "unreadable GT heat map: " + h.error().message + " (skipped)");
                        continue;
                    }
                    if (h->width != size->width || h->height != size->height) {
                        rep.skip(gt, "heat map is " + std::to_string(h->width) + "x" +
                                         std::to_string(h->height) + " but its image is " +
                                         std::to_string(size->width) + "x" + std::to_string(size->height) +
                                         " (skipped)");
                        continue;
                    }
                    mask m(h->width, h->height);
                    const double t = double(opt.heatmap_threshold);
                    for (size_t i = 0; i < h->values.size(); ++i) m.data()[i] = h->values[i] >= t ? 1 : 0;
                    rle r = rle_encode(m.view());
                    if (rle_area(r) == 0) ++empty_masks;
                    const std::string heat_rel = "heatmaps/" + split_folder + "/" + gt_rel;
                    sample s;
                    s.id = split_folder + "/" + action + "/" + object + "/" + stem;
                    s.width = size->width;
                    s.height = size->height;
                    s.instruction = "What part of the " + object + " should we interact with in order to " +
                                    action + " it?";
                    s.object = object;
                    s.affordance = action;
                    s.split = split;
                    mask_ref mr;
                    mr.inline_rle = std::move(r);
                    s.gt_masks.push_back(std::move(mr));
                    s.gt_heatmap = heat_rel;
                    nlohmann::ordered_json extra;
                    extra["heatmap_threshold"] = opt.heatmap_threshold;
                    s.extra_json = extra.dump();
                    if (status a = out.add_file(heat_rel, *bytes); !a) return a;
                    status a = out.add(std::move(s), image);
                    if (!a) {
                        if (a.error().code != errc::duplicate_id) return a;
                        rep.skip(image, a.error().message + " (skipped)");
                        continue;
                    }
                    ++rep.written;
                }
            }
        }
        if (no_gt > 0)
            rep.problems.push_back(ego + ": " + std::to_string(no_gt) + " images have no GT heat map under " +
                                   gt_root + "/ (skipped; AGD20K has GT for its test splits only), e.g. " +
                                   first_no_gt);
    }
    if (!any_split)
        return make_error(errc::invalid_argument,
                          "no split named '" + opt.split +
                              "' here (splits are the folders holding egocentric/: e.g. testset or test)",
                          "--split");
    if (empty_masks > 0)
        rep.notes.push_back(
            opt.src + ": " + std::to_string(empty_masks) +
            " heat maps have no pixel >= " + std::to_string(opt.heatmap_threshold) +
            ": their masks are empty (kept: the heat map is their GT; lower --heatmap-threshold for masks)");
    return ok();
}

}  // namespace aff::native
