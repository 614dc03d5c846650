// `affordance export --data DIR [--pred FILE] --out DIR --format coco|png|easyr1|reasonaff`: a dataset
// (its GT, or a predictions file's masks) in the formats other tools read. docs/formats.md,
// "Exporting", is the reference for every file written here:
//   coco       OUT/instances.json   COCO instances, compressed RLE, iscrowd 0, one category per affordance
//   png        OUT/masks/<id>.png + OUT/instructions.jsonl (the `import --from masks` layout)
//   easyr1     OUT/train.jsonl      EasyR1 / ReasonAff train rows (problem, image, solution, aff_name, part_name)
//   reasonaff  OUT/reasonaff.jsonl  the same rows + mask (COCO RLE), img_height, img_width, bboxes
// and always OUT/images/ (links to the images, or copies), OUT/export.jsonl (the sidecar: labels, the
// prediction's response and review fields) and OUT/export.json (what was exported, and what was not).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/mask.h"
#include "aff/rle.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/dataset_writer.h"
#include "io/files.h"

namespace aff::cli {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

inline constexpr int export_format_version = 1;

struct export_options {
    std::string data, pred, out, format;
    bool copy_images = false, no_images = false, overwrite = false, skip_bad = false, quiet = false;
    int list = 20;
};

void print_error(const error& e) { std::fprintf(stderr, "error: %s\n", error_string(e).c_str()); }

ojson num(double v) {
    if (v == double(int64_t(v)) && v > -9e15 && v < 9e15) return int64_t(v);
    return v;
}

ojson rle_object(const rle& r) {
    ojson o;
    o["size"] = {r.height, r.width};
    o["counts"] = rle_to_string(r);
    return o;
}

// Keys of a prediction line carried to the sidecar as they are: a judge's verdict, review decisions.
bool is_review_key(const std::string& k) {
    static const char* const exact[] = {"judge", "verdict", "decision", "decisions", "review", "reviews"};
    for (const char* e : exact)
        if (k == e) return true;
    for (const char* p : {"judge_", "verdict_", "decision_", "review_"})
        if (k.rfind(p, 0) == 0) return true;
    return false;
}

// One exported sample.
struct record {
    size_t index = 0;              // into the dataset
    std::vector<rle> parts;        // GT masks, or the prediction's masks
    rle merged;                    // their union
    const prediction* pred = nullptr;
    std::string image_rel;         // under OUT/images/
};

// "a/b.png" -> "a/b-2.png"
std::string numbered(const std::string& rel, int k) {
    fs::path p(rel);
    std::string name = p.stem().string() + "-" + std::to_string(k) + p.extension().string();
    return (p.parent_path() / name).string();
}

// File-name-safe version of a sample id.
std::string safe_name(const std::string& id) {
    std::string s;
    for (unsigned char c : id) s.push_back(std::isalnum(c) || c == '-' || c == '_' || c == '.' ? char(c) : '_');
    if (s.empty() || s[0] == '.') s.insert(s.begin(), '_');
    return s;
}

bool parse_uint(const std::string& s, uint64_t& v) {
    if (s.empty() || s.size() > 15 || (s.size() > 1 && s[0] == '0')) return false;
    v = 0;
    for (char c : s) {
        if (c < '0' || c > '9') return false;
        v = v * 10 + uint64_t(c - '0');
    }
    return true;
}

// EasyR1 / ReasonAff items: original-pixel boxes and points.
struct item {
    box b;
    point p;
};

// The distance-transform peak of a mask, computed on its box grown by one pixel (exact: every
// foreground pixel's nearest background pixel lies inside that frame, and ties keep row-major order).
point part_point(const rle& r, const box& b) {
    mask full = rle_to_mask(r);
    const int x0 = std::max(0, int(b.x1) - 1), y0 = std::max(0, int(b.y1) - 1);
    const int x1 = std::min(r.width - 1, int(b.x2) + 1), y1 = std::min(r.height - 1, int(b.y2) + 1);
    mask_view crop(full.data() + size_t(y0) * size_t(r.width) + size_t(x0), x1 - x0 + 1, y1 - y0 + 1, r.width);
    point p;
    mask_point(crop, p);
    return {p.x + x0, p.y + y0};
}

// ref: affordance-r1.md section 3 (Seg-Zero's GT recipe): tight inclusive box, distance-transform peak.
std::vector<item> items_of(const sample& s, const record& rec) {
    std::vector<item> out;
    if (!rec.pred && !s.gt_boxes.empty() && s.gt_boxes.size() == s.gt_points.size()) {
        for (size_t i = 0; i < s.gt_boxes.size(); ++i) out.push_back({s.gt_boxes[i], s.gt_points[i]});
        return out;
    }
    for (const rle& r : rec.parts) {
        box b;
        if (!rle_box(r, b)) continue;
        out.push_back({b, part_point(r, b)});
    }
    return out;
}

// The solution string as Python's json.dumps writes it (", " and ": "), in the 840 model space with the
// training data's rule x' = int(x * 840 / W + 0.5) (ref: affordance-r1.md section 2).
std::string solution_string(const std::vector<item>& items, extent img) {
    std::string s = "[";
    auto n = [](double v) {
        ojson j = num(v);
        return j.dump();
    };
    for (size_t i = 0; i < items.size(); ++i) {
        const box b = box_original_to_model(items[i].b, img);
        const point p = point_original_to_model(items[i].p, img);
        if (i) s += ", ";
        s += "{\"bbox_2d\": [" + n(b.x1) + ", " + n(b.y1) + ", " + n(b.x2) + ", " + n(b.y2) + "], \"point_2d\": [" + n(p.x) +
             ", " + n(p.y) + "]}";
    }
    return s + "]";
}

int run_export(const export_options& o) {
    native::load_options lo;
    lo.skip_bad = o.skip_bad;
    result<native::dataset> ds = native::dataset_load(o.data, lo);
    if (!ds) {
        print_error(ds.error());
        std::fprintf(stderr, "fix the line, or pass --skip-bad to report bad lines and go on\n");
        return 1;
    }
    std::optional<native::prediction_set> ps;
    if (!o.pred.empty()) {
        result<native::prediction_set> p = native::predictions_load(o.pred, &ds.value(), lo);
        if (!p) {
            print_error(p.error());
            std::fprintf(stderr, "fix the line, or pass --skip-bad to report bad lines and go on\n");
            return 1;
        }
        ps = std::move(p.value());
    }
    std::vector<std::string> problems;
    for (const error& e : ds->report.problems) problems.push_back(error_string(e));
    if (ps)
        for (const error& e : ps->report.problems) problems.push_back(error_string(e));

    const std::string main_file = o.format == "coco"    ? "instances.json"
                                  : o.format == "png"   ? "instructions.jsonl"
                                  : o.format == "easyr1" ? "train.jsonl"
                                                         : "reasonaff.jsonl";
    {
        std::error_code ec;
        if (fs::exists(o.out, ec) && fs::equivalent(o.out, o.data, ec)) {
            std::fprintf(stderr, "error: %s: --out is the dataset folder itself; export into another folder\n", o.out.c_str());
            return 1;
        }
        if (native::file_exists(o.out)) {
            std::fprintf(stderr, "error: %s: --out is a file; name a folder (it is created if missing)\n", o.out.c_str());
            return 1;
        }
        if (native::file_exists(native::path_join(o.out, main_file)) && !o.overwrite) {
            std::fprintf(stderr, "error: %s: already holds an export (%s); choose another --out or pass --overwrite\n",
                         o.out.c_str(), main_file.c_str());
            return 1;
        }
    }
    if (status s = native::make_dirs(o.out); !s) {
        print_error(s.error());
        return 1;
    }
    if (!o.quiet)
        std::fprintf(stderr, "affordance export --format %s: %s%s%s -> %s (%zu samples)\n", o.format.c_str(), o.data.c_str(),
                     ps ? " with predictions " : "", ps ? o.pred.c_str() : "", o.out.c_str(), ds->samples.size());

    // Pass 1: the masks of every sample (GT, or the prediction's) and the images' places.
    std::vector<record> recs;
    recs.reserve(ds->samples.size());
    std::unordered_map<std::string, std::string> image_rel_of;  // source path -> rel under images/
    std::unordered_set<std::string> used_rel;
    for (size_t i = 0; i < ds->samples.size(); ++i) {
        const sample& s = ds->samples[i];
        record rec;
        rec.index = i;
        if (ps) {
            auto it = ps->index.find(s.id);
            if (it == ps->index.end()) {
                problems.push_back("sample '" + s.id + "': no prediction in " + o.pred + " (not exported)");
                continue;
            }
            const prediction& p = ps->preds[it->second];
            if (!p.has_masks) {
                problems.push_back(o.pred + ":" + std::to_string(ps->line_of[it->second]) + ": prediction for '" + s.id +
                                   "' has no 'masks' (run the segmenter first; not exported)");
                continue;
            }
            bool bad = false;
            for (const rle& r : p.masks)
                if (r.height != s.height || r.width != s.width) {
                    problems.push_back(o.pred + ":" + std::to_string(ps->line_of[it->second]) + ": prediction for '" + s.id +
                                       "' has a mask of size [" + std::to_string(r.height) + ", " + std::to_string(r.width) +
                                       "], the sample is [" + std::to_string(s.height) + ", " + std::to_string(s.width) +
                                       "] (not exported)");
                    bad = true;
                    break;
                }
            if (bad) continue;
            rec.parts = p.masks;
            rec.pred = &p;
        } else {
            result<std::vector<rle>> parts = native::dataset_gt_parts(*ds, s);
            if (!parts) {
                problems.push_back(error_string(parts.error()) + " (not exported)");
                continue;
            }
            rec.parts = std::move(parts.value());
        }
        if (rec.parts.empty()) {
            rec.merged = rle_empty(s.height, s.width);
        } else if (rec.parts.size() == 1) {  // as it is (as pycocotools' merge of one mask): byte-equal counts
            rec.merged = rec.parts[0];
        } else {
            result<rle> m = rle_merge(rec.parts);
            if (!m) {
                problems.push_back("sample '" + s.id + "': " + m.error().message + " (not exported)");
                continue;
            }
            rec.merged = std::move(m.value());
        }
        // The image's place under OUT/images: its path below the dataset's images/, else its file name.
        const std::string source = native::path_join(ds->dir, s.image);
        std::error_code ec;
        const fs::path abs = fs::absolute(source, ec);
        const std::string key = ec ? source : abs.lexically_normal().string();
        auto found = image_rel_of.find(key);
        if (found != image_rel_of.end()) {
            rec.image_rel = found->second;
        } else {
            std::string rel = fs::path(s.image).lexically_normal().string();
            if (rel.rfind("images/", 0) == 0) rel = rel.substr(7);
            if (rel.empty() || rel[0] == '/' || rel.find("..") != std::string::npos) rel = fs::path(s.image).filename().string();
            for (int k = 2; used_rel.count(rel); ++k) rel = numbered(rel, k);
            used_rel.insert(rel);
            image_rel_of.emplace(key, rel);
            rec.image_rel = rel;
            if (!o.no_images) {
                const std::string dest = native::path_join(native::path_join(o.out, "images"), rel);
                status st = native::make_dirs(fs::path(dest).parent_path().string());
                if (st) st = native::file_link_or_copy(source, dest, !o.copy_images);
                if (!st) {
                    problems.push_back(error_string(st.error()) + " (image of sample '" + s.id + "'; the sample is exported)");
                }
            }
        }
        recs.push_back(std::move(rec));
        if (!o.quiet && (i + 1) % 1000 == 0) std::fprintf(stderr, "  %zu/%zu samples\n", i + 1, ds->samples.size());
    }
    if (recs.empty()) {
        for (const std::string& p : problems) std::fprintf(stderr, "skipped: %s\n", p.c_str());
        std::fprintf(stderr, "error: nothing to export from %s\n", o.data.c_str());
        return 1;
    }

    // COCO ids: the sample ids' own "<image_id>_<annotation id>" when every exported sample has one
    // and they are consistent (so that import -> export -> import keeps the numbering), else 1, 2, ...
    std::vector<uint64_t> image_id(recs.size()), ann_id(recs.size());
    bool natural = true;
    {
        std::unordered_map<std::string, uint64_t> by_image;
        std::unordered_map<uint64_t, std::string> image_of;
        std::unordered_set<uint64_t> anns;
        for (size_t r = 0; r < recs.size() && natural; ++r) {
            const std::string& id = ds->samples[recs[r].index].id;
            const size_t u = id.find('_');
            uint64_t a = 0, b = 0;
            if (u == std::string::npos || !parse_uint(id.substr(0, u), a) || !parse_uint(id.substr(u + 1), b)) {
                natural = false;
                break;
            }
            auto [it, fresh] = by_image.emplace(recs[r].image_rel, a);
            auto [jt, fresh2] = image_of.emplace(a, recs[r].image_rel);
            if ((!fresh && it->second != a) || (!fresh2 && jt->second != recs[r].image_rel) || !anns.insert(b).second) natural = false;
            image_id[r] = a;
            ann_id[r] = b;
        }
        if (!natural) {
            std::unordered_map<std::string, uint64_t> seq;
            for (size_t r = 0; r < recs.size(); ++r) {
                auto [it, fresh] = seq.emplace(recs[r].image_rel, seq.size() + 1);
                image_id[r] = it->second;
                ann_id[r] = r + 1;
            }
        }
    }

    std::string sidecar;
    std::string main_text;
    std::unordered_map<std::string, std::string> mask_file;  // sample id -> masks/<name>.png (png)
    if (o.format == "coco") {
        std::vector<std::string> labels;
        for (const record& r : recs) {
            const std::string& a = ds->samples[r.index].affordance;
            labels.push_back(a.empty() ? "unlabeled" : a);
        }
        std::vector<std::string> names = labels;
        std::sort(names.begin(), names.end());
        names.erase(std::unique(names.begin(), names.end()), names.end());
        std::unordered_map<std::string, int> cat_id;
        ojson cats = ojson::array();
        for (size_t k = 0; k < names.size(); ++k) {
            cat_id[names[k]] = int(k + 1);
            cats.push_back({{"id", k + 1}, {"name", names[k]}, {"supercategory", "affordance"}});
        }
        ojson images = ojson::array(), anns = ojson::array();
        std::unordered_set<uint64_t> image_written;
        for (size_t r = 0; r < recs.size(); ++r) {
            const sample& s = ds->samples[recs[r].index];
            if (image_written.insert(image_id[r]).second) {
                ojson im;
                im["id"] = image_id[r];
                im["file_name"] = recs[r].image_rel;
                im["width"] = s.width;
                im["height"] = s.height;
                images.push_back(im);
            }
            const coco_bbox bb = rle_bbox(recs[r].merged);
            ojson a;
            a["id"] = ann_id[r];
            a["image_id"] = image_id[r];
            a["category_id"] = cat_id[labels[r]];
            a["segmentation"] = rle_object(recs[r].merged);
            a["area"] = rle_area(recs[r].merged);
            a["bbox"] = {num(bb.x), num(bb.y), num(bb.w), num(bb.h)};
            a["iscrowd"] = 0;
            a["sample_id"] = s.id;
            a["instruction"] = s.instruction;
            a["object"] = s.object;
            a["part"] = s.part;
            a["affordance"] = s.affordance;
            a["split"] = s.split;
            if (!recs[r].pred && !s.gt_boxes.empty()) {
                ojson b = ojson::array();
                for (const box& x : s.gt_boxes) b.push_back({num(x.x1), num(x.y1), num(x.x2), num(x.y2)});
                a["gt_boxes"] = b;
            }
            if (!recs[r].pred && !s.gt_points.empty()) {
                ojson b = ojson::array();
                for (const point& x : s.gt_points) b.push_back({num(x.x), num(x.y)});
                a["gt_points"] = b;
            }
            anns.push_back(std::move(a));
        }
        ojson root;
        root["info"] = {{"description", "exported by affordance export"},
                        {"format", "affordance-studio/coco-export"},
                        {"version", export_format_version},
                        {"dataset", o.data},
                        {"masks", ps ? "predictions" : "ground truth"}};
        if (ps) root["info"]["predictions"] = o.pred;
        root["licenses"] = ojson::array();
        root["images"] = std::move(images);
        root["annotations"] = std::move(anns);
        root["categories"] = std::move(cats);
        main_text = root.dump() + "\n";
    } else if (o.format == "png") {
        if (status st = native::make_dirs(native::path_join(o.out, "masks")); !st) {
            print_error(st.error());
            return 1;
        }
        std::unordered_set<std::string> used;
        for (const record& r : recs) {
            const sample& s = ds->samples[r.index];
            std::string name = safe_name(s.id);
            for (int k = 2; used.count(name); ++k) name = safe_name(s.id) + "-" + std::to_string(k);
            used.insert(name);
            const std::string rel = "masks/" + name + ".png";
            mask_file[s.id] = rel;
            mask m = rle_to_mask(r.merged);
            std::vector<uint8_t> png = png_encode_mask(m.view());
            status st = native::file_write_atomic(native::path_join(o.out, rel), std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
            if (!st) {
                print_error(st.error());
                return 1;
            }
            ojson l;
            l["id"] = s.id;
            l["image"] = "images/" + r.image_rel;
            l["mask"] = rel;
            l["instruction"] = s.instruction;
            l["object"] = s.object;
            l["part"] = s.part;
            l["affordance"] = s.affordance;
            l["split"] = s.split;
            main_text += l.dump() + "\n";
        }
    } else {  // easyr1, reasonaff
        const bool full = o.format == "reasonaff";
        for (const record& r : recs) {
            const sample& s = ds->samples[r.index];
            const extent img{s.width, s.height};
            std::vector<item> items = items_of(s, r);
            ojson l;
            l["id"] = s.id;
            l["problem"] = s.instruction;
            l["image"] = "images/" + r.image_rel;
            l["solution"] = solution_string(items, img);
            l["aff_name"] = s.affordance;
            l["part_name"] = s.part;
            if (full) {
                l["mask"] = rle_object(r.merged);
                l["img_height"] = s.height;
                l["img_width"] = s.width;
                ojson b = ojson::array();
                for (const item& it : items) b.push_back({num(it.b.x1), num(it.b.y1), num(it.b.x2), num(it.b.y2)});
                l["bboxes"] = b;
            }
            main_text += l.dump() + "\n";
        }
    }

    // The sidecar: one line per exported sample.
    for (size_t r = 0; r < recs.size(); ++r) {
        const sample& s = ds->samples[recs[r].index];
        ojson l;
        l["id"] = s.id;
        l["image"] = "images/" + recs[r].image_rel;
        l["instruction"] = s.instruction;
        l["object"] = s.object;
        l["part"] = s.part;
        l["affordance"] = s.affordance;
        l["split"] = s.split;
        l["area"] = rle_area(recs[r].merged);
        if (o.format == "coco") {
            l["image_id"] = image_id[r];
            l["annotation_id"] = ann_id[r];
        } else if (o.format == "png") {
            l["mask"] = mask_file[s.id];
        }
        if (const prediction* p = recs[r].pred) {
            if (p->response) l["response"] = *p->response;
            if (!p->extra_json.empty()) {
                nlohmann::json extra = nlohmann::json::parse(p->extra_json, nullptr, false);
                if (extra.is_object())
                    for (auto it = extra.begin(); it != extra.end(); ++it)
                        if (is_review_key(it.key())) l[it.key()] = it.value();
            }
        }
        sidecar += l.dump() + "\n";
    }

    if (status st = native::file_write_atomic(native::path_join(o.out, main_file), main_text); !st) {
        print_error(st.error());
        return 1;
    }
    if (status st = native::file_write_atomic(native::path_join(o.out, "export.jsonl"), sidecar); !st) {
        print_error(st.error());
        return 1;
    }
    ojson manifest;
    manifest["format"] = "affordance-studio/export";
    manifest["version"] = export_format_version;
    manifest["kind"] = o.format;
    manifest["dataset"] = o.data;
    manifest["predictions"] = ps ? ojson(o.pred) : ojson(nullptr);
    manifest["file"] = main_file;
    manifest["samples"] = ds->samples.size();
    manifest["exported"] = recs.size();
    manifest["not_exported"] = ds->samples.size() - recs.size();
    manifest["coco_ids"] = o.format == "coco" ? ojson(natural ? "from sample ids" : "sequential") : ojson(nullptr);
    manifest["images"] = o.no_images ? "not written" : (o.copy_images ? "copied" : "linked");
    manifest["problems"] = problems;
    if (status st = native::file_write_atomic(native::path_join(o.out, "export.json"), manifest.dump(2) + "\n"); !st) {
        print_error(st.error());
        return 1;
    }

    const size_t shown = std::min(problems.size(), size_t(std::max(0, o.list)));
    for (size_t i = 0; i < shown; ++i) std::fprintf(stderr, "skipped: %s\n", problems[i].c_str());
    if (problems.size() > shown)
        std::fprintf(stderr, "skipped: ... and %zu more (all of them are in %s)\n", problems.size() - shown,
                     native::path_join(o.out, "export.json").c_str());
    std::printf("exported %zu of %zu samples (%s%s) to %s\n", recs.size(), ds->samples.size(), o.format.c_str(),
                ps ? ", predicted masks" : ", ground truth", native::path_join(o.out, main_file).c_str());
    return 0;
}

}  // namespace

void export_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<export_options>();
    CLI::App* c = app.add_subcommand("export", "Write a dataset (or predictions) as COCO, PNG masks, EasyR1 or ReasonAff rows");
    c->add_option("--data", o->data, "Dataset folder (with samples.jsonl)")->required();
    c->add_option("--pred", o->pred, "Export these predictions' masks (their union per sample) instead of the GT");
    c->add_option("--out", o->out, "Output folder (created if missing)")->required();
    c->add_option("--format", o->format, "coco (instances.json, compressed RLE), png (masks/*.png + instructions.jsonl), easyr1 (train.jsonl), reasonaff (reasonaff.jsonl)")
        ->required()
        ->check(CLI::IsMember({"coco", "png", "easyr1", "reasonaff"}));
    c->add_flag("--copy-images", o->copy_images, "Copy the images into OUT/images instead of linking them");
    c->add_flag("--no-images", o->no_images, "Do not write OUT/images (the files still name images/<path>)");
    c->add_flag("--overwrite", o->overwrite, "Replace an export already in --out");
    c->add_flag("--skip-bad", o->skip_bad, "Report bad dataset/prediction lines and go on instead of failing");
    c->add_flag("--quiet", o->quiet, "No progress on stderr");
    c->add_option("--list-problems", o->list, "How many problems to list on stderr (all go to OUT/export.json)");
    c->callback([o, &exit_code] { exit_code = run_export(*o); });
}

}  // namespace aff::cli
