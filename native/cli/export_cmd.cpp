// `affordance export --data DIR [--pred FILE] --out DIR --format coco|png|easyr1|reasonaff
// [--decisions FILE|none]`: a dataset (its GT, or a predictions file's masks) in the formats other tools
// read; with a review decisions journal (DIR/review/decisions.jsonl, or --decisions), the CURATED dataset:
// only the samples aff::curate() keeps, with their fixed masks. docs/formats.md, "Exporting" and "Curated
// export", is the reference for every file written here:
//   coco       OUT/instances.json   COCO instances, compressed RLE, iscrowd 0, one category per affordance
//   png        OUT/masks/<id>.png + OUT/instructions.jsonl (the `import --from masks` layout)
//   easyr1     OUT/train.jsonl      EasyR1 / ReasonAff train rows (problem, image, solution, aff_name, part_name)
//   reasonaff  OUT/reasonaff.jsonl  the same rows + mask (COCO RLE), img_height, img_width, bboxes
// and always OUT/images/ (links to the images, or copies), OUT/export.jsonl (the sidecar: labels, the
// prediction's response and review fields, the decision) and OUT/export.json (what was exported, and what
// was not, by reason). The work is aff::native::export_dataset (io/export.h), which the review server
// calls in-process; the command prints its report.
#include <algorithm>
#include <cctype>
#include <cmath>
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
#include "aff/dataset.h"
#include "aff/review.h"
#include "aff/rle.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/dataset_writer.h"
#include "io/export.h"
#include "io/files.h"

namespace aff::native {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

using cli::json_num;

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
    std::vector<rle> parts;        // GT masks, or the prediction's masks (curated: the kept masks)
    rle merged;                    // their union
    const prediction* pred = nullptr;
    std::string image_rel;         // under OUT/images/
    bool fixed = false;            // curated: some mask is a reviewer's fix (GT boxes no longer apply)
    std::optional<curated> cur;    // curated: what curate() decided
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

// ref: affordance-r1.md section 3 (Seg-Zero's GT recipe): tight inclusive box, distance-transform peak.
// The peak is rle_point's, the rule `affordance derive` uses (computed on the box grown by one pixel,
// outside the image counted as background). An error when a part's window is too large to decode.
result<std::vector<item>> items_of(const sample& s, const record& rec) {
    std::vector<item> out;
    if (!rec.pred && !rec.fixed && !s.gt_boxes.empty() && s.gt_boxes.size() == s.gt_points.size()) {
        for (size_t i = 0; i < s.gt_boxes.size(); ++i) out.push_back({s.gt_boxes[i], s.gt_points[i]});
        return out;
    }
    for (const rle& r : rec.parts) {
        box b;
        if (!rle_box(r, b)) continue;
        result<std::optional<point>> p = rle_point(r);
        if (!p) {
            error e = p.error();
            e.message = "sample '" + s.id + "': " + e.message;
            return e;
        }
        if (p->has_value()) out.push_back({b, **p});
    }
    return out;
}

// The solution string as Python's json.dumps writes it (", " and ": "), in the 840 model space with the
// training data's rule x' = int(x * 840 / W + 0.5) (ref: affordance-r1.md section 2).
std::string solution_string(const std::vector<item>& items, extent img) {
    std::string s = "[";
    auto n = [](double v) {
        ojson j = json_num(v);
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

error in_file(error e, const std::string& file) {
    if (e.file.empty()) e.file = file;
    return e;
}

// The prediction's per-item masks (`item_masks`, written by `affordance segment`: one per answer item),
// read from the line's kept extra fields; empty when the line has none.
result<std::vector<rle>> item_masks_of(const prediction& p) {
    std::vector<rle> out;
    if (p.extra_json.empty()) return out;
    nlohmann::json e = nlohmann::json::parse(p.extra_json, nullptr, false);
    if (!e.is_object()) return out;
    auto it = e.find("item_masks");
    if (it == e.end() || it->is_null()) return out;
    if (!it->is_array()) return make_error(errc::wrong_type, "must be a list of COCO RLE objects", "item_masks");
    for (size_t i = 0; i < it->size(); ++i) {
        result<rle> r = rle_parse_json((*it)[i].dump());
        if (!r) {
            error err = r.error();
            err.field = "item_masks[" + std::to_string(i) + "]" + (err.field.empty() ? "" : "." + err.field);
            err.column = -1;
            return err;
        }
        out.push_back(std::move(r.value()));
    }
    return out;
}

ojson target_json(const target_state& t) {
    ojson j;
    j["verdict"] = verdict_name(t.v);
    j["note"] = t.note;
    j["user"] = t.user;
    j["time_ms"] = t.time_ms;
    j["seq"] = t.seq;
    j["mask_source"] = t.mask_source;
    j["fixed"] = bool(t.mask);
    return j;
}

// The sidecar's `decision`: the sample-level decision, every item decision, and what curate() kept.
ojson decision_json(const sample_review* r, const curated& c) {
    ojson d = target_json(r ? r->sample : target_state{});
    d["status"] = review_status_name(c.status);
    d["kept_items"] = c.items;
    d["fixed_mask"] = c.fixed;
    ojson items = ojson::array();
    if (r)
        for (const auto& [k, t] : r->items) {
            ojson e;
            e["item"] = k;
            const ojson tj = target_json(t);
            for (auto it = tj.begin(); it != tj.end(); ++it) e[it.key()] = it.value();
            items.push_back(std::move(e));
        }
    d["items"] = std::move(items);
    return d;
}

bool size_is(const rle& r, const sample& s) { return r.height == s.height && r.width == s.width; }

}  // namespace

result<export_report> export_dataset(const export_options& o) {
    if (o.format != "coco" && o.format != "png" && o.format != "easyr1" && o.format != "reasonaff")
        return make_error(errc::invalid_argument, "unknown export format '" + o.format + "': use coco, png, easyr1 or reasonaff");
    load_options lo;
    lo.skip_bad = o.skip_bad;
    result<dataset> ds = dataset_load(o.data, lo);
    if (!ds) return ds.error();
    std::optional<prediction_set> ps;
    if (!o.pred.empty()) {
        result<prediction_set> p = predictions_load(o.pred, &ds.value(), lo);
        if (!p) return p.error();
        ps = std::move(p.value());
    }
    std::vector<std::string> problems;
    for (const error& e : ds->report.problems) problems.push_back(error_string(e));
    if (ps)
        for (const error& e : ps->report.problems) problems.push_back(error_string(e));

    // The review decisions: an in-process state, a journal file, or none.
    review_state journal_state;
    const review_state* state = nullptr;
    std::string journal_path;
    replay_report rep;
    bool have_rep = false;
    if (o.state) {
        state = o.state;
        journal_path = o.decisions.empty() ? std::string("(in-process)") : o.decisions;
    } else if (o.decisions != "none") {
        journal_path = o.decisions.empty() ? path_join(path_join(o.data, "review"), "decisions.jsonl") : o.decisions;
        bool empty_default = false;
        if (file_exists(journal_path)) {
            result<std::string> text = file_read(journal_path);
            if (!text) return text.error();
            journal_state = journal_replay(*text, &rep);
            // The studio creates the journal when it opens the dataset: a default journal without a
            // single line means nothing was reviewed yet, and the export is the plain one.
            empty_default = o.decisions.empty() && rep.lines == 0;
        }
        if (empty_default) {
            if (!o.quiet)
                std::fprintf(stderr, "note: %s holds no decisions yet: the plain export (nothing curated)\n", journal_path.c_str());
            journal_path.clear();
        } else if (file_exists(journal_path)) {
            have_rep = true;
            state = &journal_state;
            for (const error& e : rep.problems)
                problems.push_back(error_string(in_file(e, journal_path)) + " (decision line skipped)");
            if (rep.torn_tail)
                problems.push_back(journal_path + ": the last line is incomplete (a writer stopped mid-line); it is ignored");
        } else if (!o.decisions.empty()) {
            error e = make_error(errc::io_error, "decisions journal not found (pass --decisions none to export without one)");
            e.file = journal_path;
            return e;
        } else {
            journal_path.clear();
        }
    }
    const bool curated_mode = state != nullptr;
    if (curated_mode) {
        size_t unknown = 0;
        std::string first;
        for (const auto& [id, r] : state->all())
            if (!ds->index.count(id)) {
                if (!unknown++) first = id;
            }
        if (unknown)
            problems.push_back(journal_path + ": " + std::to_string(unknown) + " reviewed sample id(s) are not in " + o.data +
                               " (e.g. '" + first + "'): their decisions are ignored");
    }

    const std::string main_file = o.format == "coco"    ? "instances.json"
                                  : o.format == "png"   ? "instructions.jsonl"
                                  : o.format == "easyr1" ? "train.jsonl"
                                                         : "reasonaff.jsonl";
    {
        std::error_code ec;
        if (fs::exists(o.out, ec) && fs::equivalent(o.out, o.data, ec)) {
            error e = make_error(errc::invalid_argument, "--out is the dataset folder itself; export into another folder");
            e.file = o.out;
            return e;
        }
        if (file_exists(o.out)) {
            error e = make_error(errc::invalid_argument, "--out is a file; name a folder (it is created if missing)");
            e.file = o.out;
            return e;
        }
        if (file_exists(path_join(o.out, main_file)) && !o.overwrite) {
            error e = make_error(errc::invalid_argument,
                                 "already holds an export (" + main_file + "); choose another --out or pass --overwrite");
            e.file = o.out;
            return e;
        }
    }
    if (status s = make_dirs(o.out); !s) return s.error();
    if (!o.quiet)
        std::fprintf(stderr, "affordance export --format %s: %s%s%s%s%s -> %s (%zu samples)\n", o.format.c_str(), o.data.c_str(),
                     ps ? " with predictions " : "", ps ? o.pred.c_str() : "", curated_mode ? ", curated by " : "",
                     curated_mode ? journal_path.c_str() : "", o.out.c_str(), ds->samples.size());

    // Pass 1: the masks of every sample (GT, or the prediction's; curated: what curate() keeps) and the
    // images' places.
    std::vector<record> recs;
    recs.reserve(ds->samples.size());
    std::map<std::string, size_t> left_out;
    std::map<std::string, std::vector<std::string>> left_out_ids;
    auto leave_out = [&](const std::string& reason, const std::string& id) {
        ++left_out[reason];
        left_out_ids[reason].push_back(id);
    };
    std::unordered_map<std::string, std::string> image_rel_of;  // source path -> rel under images/
    std::unordered_set<std::string> used_rel;
    for (size_t i = 0; i < ds->samples.size(); ++i) {
        const sample& s = ds->samples[i];
        record rec;
        rec.index = i;
        std::vector<rle> item_masks;
        if (ps) {
            auto it = ps->index.find(s.id);
            if (it == ps->index.end()) {
                problems.push_back("sample '" + s.id + "': no prediction in " + o.pred + " (not exported)");
                leave_out("no_prediction", s.id);
                continue;
            }
            const prediction& p = ps->preds[it->second];
            const std::string where = o.pred + ":" + std::to_string(ps->line_of[it->second]);
            if (!p.has_masks) {
                problems.push_back(where + ": prediction for '" + s.id + "' has no 'masks' (run the segmenter first; not exported)");
                leave_out("no_masks", s.id);
                continue;
            }
            bool bad = false;
            for (const rle& r : p.masks)
                if (!size_is(r, s)) {
                    problems.push_back(where + ": prediction for '" + s.id + "' has a mask of size [" + std::to_string(r.height) +
                                       ", " + std::to_string(r.width) + "], the sample is [" + std::to_string(s.height) + ", " +
                                       std::to_string(s.width) + "] (not exported)");
                    bad = true;
                    break;
                }
            if (!bad && curated_mode) {
                result<std::vector<rle>> im = item_masks_of(p);
                if (!im) {
                    problems.push_back(where + ": field '" + im.error().field + "': " + im.error().message + " (not exported)");
                    bad = true;
                } else {
                    item_masks = std::move(im.value());
                    for (const rle& r : item_masks)
                        if (!bad && !size_is(r, s)) {
                            problems.push_back(where + ": prediction for '" + s.id + "' has an item mask of size [" +
                                               std::to_string(r.height) + ", " + std::to_string(r.width) + "], the sample is [" +
                                               std::to_string(s.height) + ", " + std::to_string(s.width) + "] (not exported)");
                            bad = true;
                        }
                }
            }
            if (bad) {
                leave_out("bad_mask", s.id);
                continue;
            }
            rec.parts = p.masks;
            rec.pred = &p;
        } else {
            result<std::vector<rle>> parts = dataset_gt_parts(*ds, s);
            if (!parts) {
                problems.push_back(error_string(parts.error()) + " (not exported)");
                leave_out("bad_mask", s.id);
                continue;
            }
            rec.parts = std::move(parts.value());
        }
        if (curated_mode) {
            const sample_review* r = state->find(s.id);
            curated c = curate(r, item_masks, rec.parts);
            if (!c.keep) {
                leave_out(c.reason, s.id);
                continue;
            }
            bool bad = false;
            for (const rle& m : c.masks)
                if (!bad && !size_is(m, s)) {
                    problems.push_back(journal_path + ": the fixed mask of sample '" + s.id + "' has size [" + std::to_string(m.height) +
                                       ", " + std::to_string(m.width) + "], the sample is [" + std::to_string(s.height) + ", " +
                                       std::to_string(s.width) + "] (not exported; fix it again in the studio)");
                    bad = true;
                }
            if (bad) {
                leave_out("bad_mask", s.id);
                continue;
            }
            rec.parts = c.masks;
            rec.fixed = c.fixed;
            rec.cur = std::move(c);
        }
        if (rec.parts.empty()) {
            rec.merged = rle_empty(s.height, s.width);
        } else if (rec.parts.size() == 1) {  // as it is (as pycocotools' merge of one mask): byte-equal counts
            rec.merged = rec.parts[0];
        } else {
            result<rle> m = rle_merge(rec.parts);
            if (!m) {
                problems.push_back("sample '" + s.id + "': " + m.error().message + " (not exported)");
                leave_out("bad_mask", s.id);
                continue;
            }
            rec.merged = std::move(m.value());
        }
        // The image's place under OUT/images: its path below the dataset's images/, else its file name.
        const std::string source = path_join(ds->dir, s.image);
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
                const std::string dest = path_join(path_join(o.out, "images"), rel);
                status st = make_dirs(fs::path(dest).parent_path().string());
                if (st) st = file_link_or_copy(source, dest, !o.copy_images);
                if (!st) {
                    problems.push_back(error_string(st.error()) + " (image of sample '" + s.id + "'; the sample is exported)");
                }
            }
        }
        recs.push_back(std::move(rec));
        if (!o.quiet && (i + 1) % 1000 == 0) std::fprintf(stderr, "  %zu/%zu samples\n", i + 1, ds->samples.size());
    }
    if (recs.empty()) {
        std::string why;
        for (const auto& [reason, n] : left_out) why += (why.empty() ? "" : ", ") + reason + " " + std::to_string(n);
        std::string msg = "nothing to export from " + o.data + " (" + std::to_string(ds->samples.size()) + " samples";
        if (!why.empty()) msg += "; left out: " + why;
        msg += ")";
        if (curated_mode)
            msg += ": no sample is accepted or fixed in " + journal_path + "; review some in `affordance review`, or pass --decisions none";
        for (size_t k = 0; k < problems.size() && k < 5; ++k) msg += "\n  " + problems[k];
        return make_error(errc::invalid_argument, msg);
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

    const std::string masks_label = std::string(curated_mode ? "curated " : "") + (ps ? "predictions" : "ground truth");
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
            a["bbox"] = {json_num(bb.x), json_num(bb.y), json_num(bb.w), json_num(bb.h)};
            a["iscrowd"] = 0;
            a["sample_id"] = s.id;
            a["instruction"] = s.instruction;
            a["object"] = s.object;
            a["part"] = s.part;
            a["affordance"] = s.affordance;
            a["split"] = s.split;
            const bool own_gt = !recs[r].pred && !recs[r].fixed;  // a fixed mask no longer matches the GT boxes
            if (own_gt && !s.gt_boxes.empty()) {
                ojson b = ojson::array();
                for (const box& x : s.gt_boxes) b.push_back({json_num(x.x1), json_num(x.y1), json_num(x.x2), json_num(x.y2)});
                a["gt_boxes"] = b;
            }
            if (own_gt && !s.gt_points.empty()) {
                ojson b = ojson::array();
                for (const point& x : s.gt_points) b.push_back({json_num(x.x), json_num(x.y)});
                a["gt_points"] = b;
            }
            anns.push_back(std::move(a));
        }
        ojson root;
        root["info"] = {{"description", "exported by affordance export"},
                        {"format", "affordance-studio/coco-export"},
                        {"version", export_format_version},
                        {"dataset", o.data},
                        {"masks", masks_label}};
        if (ps) root["info"]["predictions"] = o.pred;
        if (curated_mode) root["info"]["decisions"] = journal_path;
        root["licenses"] = ojson::array();
        root["images"] = std::move(images);
        root["annotations"] = std::move(anns);
        root["categories"] = std::move(cats);
        main_text = root.dump() + "\n";
    } else if (o.format == "png") {
        if (status st = make_dirs(path_join(o.out, "masks")); !st) return st.error();
        std::unordered_set<std::string> used;
        for (const record& r : recs) {
            const sample& s = ds->samples[r.index];
            std::string name = safe_name(s.id);
            for (int k = 2; used.count(name); ++k) name = safe_name(s.id) + "-" + std::to_string(k);
            used.insert(name);
            const std::string rel = "masks/" + name + ".png";
            mask_file[s.id] = rel;
            if (status big = rle_check_decodable(s.height, s.width, "sample '" + s.id + "'"); !big)
                return big.error();
            mask m = rle_to_mask(r.merged);
            std::vector<uint8_t> png = png_encode_mask(m.view());
            status st = file_write_atomic(path_join(o.out, rel), std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
            if (!st) return st.error();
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
            result<std::vector<item>> got = items_of(s, r);
            if (!got) return got.error();
            const std::vector<item>& items = *got;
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
                for (const item& it : items) b.push_back({json_num(it.b.x1), json_num(it.b.y1), json_num(it.b.x2), json_num(it.b.y2)});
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
        if (recs[r].cur) l["decision"] = decision_json(state->find(s.id), *recs[r].cur);
        sidecar += l.dump(-1, ' ', false, ojson::error_handler_t::replace) + "\n";
    }

    if (status st = file_write_atomic(path_join(o.out, main_file), main_text); !st) return st.error();
    if (status st = file_write_atomic(path_join(o.out, "export.jsonl"), sidecar); !st) return st.error();
    ojson manifest;
    manifest["format"] = "affordance-studio/export";
    manifest["version"] = export_format_version;
    manifest["kind"] = o.format;
    manifest["dataset"] = o.data;
    manifest["predictions"] = ps ? ojson(o.pred) : ojson(nullptr);
    manifest["masks"] = masks_label;
    manifest["file"] = main_file;
    manifest["samples"] = ds->samples.size();
    manifest["exported"] = recs.size();
    manifest["not_exported"] = ds->samples.size() - recs.size();
    manifest["curated"] = curated_mode;
    manifest["decisions"] = curated_mode ? ojson(journal_path) : ojson(nullptr);
    if (have_rep) {
        manifest["journal"] = {{"lines", rep.lines},
                               {"applied", rep.applied},
                               {"skipped", rep.problems.size()},
                               {"torn_tail", rep.torn_tail},
                               {"last_seq", journal_state.last_seq()}};
    } else {
        manifest["journal"] = nullptr;
    }
    manifest["kept"] = recs.size();
    ojson lo_counts = ojson::object(), lo_ids = ojson::object();
    for (const auto& [reason, n] : left_out) lo_counts[reason] = n;
    for (const auto& [reason, ids] : left_out_ids) lo_ids[reason] = ids;
    manifest["left_out"] = std::move(lo_counts);
    manifest["left_out_samples"] = std::move(lo_ids);
    manifest["coco_ids"] = o.format == "coco" ? ojson(natural ? "from sample ids" : "sequential") : ojson(nullptr);
    manifest["images"] = o.no_images ? "not written" : (o.copy_images ? "copied" : "linked");
    manifest["problems"] = problems;
    export_report report;
    report.manifest_json = manifest.dump(2, ' ', false, ojson::error_handler_t::replace) + "\n";
    if (status st = file_write_atomic(path_join(o.out, "export.json"), report.manifest_json); !st) return st.error();
    report.main_file = path_join(o.out, main_file);
    report.samples = ds->samples.size();
    report.exported = recs.size();
    report.not_exported = ds->samples.size() - recs.size();
    report.curated = curated_mode;
    report.decisions = curated_mode ? journal_path : std::string();
    report.left_out = std::move(left_out);
    report.problems = std::move(problems);
    return report;
}

}  // namespace aff::native

namespace aff::cli {

namespace {

struct export_cli {
    native::export_options o;
    int list = 20;
};

int run_export(const export_cli& c) {
    result<native::export_report> r = native::export_dataset(c.o);
    if (!r) {
        std::fprintf(stderr, "error: %s\n", error_string(r.error()).c_str());
        if (r.error().line > 0) std::fprintf(stderr, "fix the line, or pass --skip-bad to report bad lines and go on\n");
        return r.error().code == errc::invalid_argument && r.error().message.rfind("unknown export format", 0) == 0 ? 2 : 1;
    }
    const native::export_report& rep = r.value();
    const size_t shown = std::min(rep.problems.size(), size_t(std::max(0, c.list)));
    for (size_t i = 0; i < shown; ++i) std::fprintf(stderr, "skipped: %s\n", rep.problems[i].c_str());
    if (rep.problems.size() > shown)
        std::fprintf(stderr, "skipped: ... and %zu more (all of them are in %s)\n", rep.problems.size() - shown,
                     native::path_join(c.o.out, "export.json").c_str());
    std::string why;
    for (const auto& [reason, n] : rep.left_out) why += (why.empty() ? "" : ", ") + reason + " " + std::to_string(n);
    std::printf("exported %zu of %zu samples (%s%s) to %s\n", rep.exported, rep.samples, c.o.format.c_str(),
                rep.curated ? (c.o.pred.empty() ? ", curated ground truth" : ", curated predictions")
                            : (c.o.pred.empty() ? ", ground truth" : ", predicted masks"),
                rep.main_file.c_str());
    if (rep.curated) std::printf("decisions: %s; left out: %s\n", rep.decisions.c_str(), why.empty() ? "none" : why.c_str());
    return 0;
}

}  // namespace

void export_register(CLI::App& app, int& exit_code) {
    auto c = std::make_shared<export_cli>();
    native::export_options& o = c->o;
    CLI::App* sub = app.add_subcommand("export", "Write a dataset (or predictions; or the reviewed, curated selection) as COCO, PNG masks, EasyR1 or ReasonAff rows");
    sub->add_option("--data", o.data, "Dataset folder (with samples.jsonl)")->required();
    sub->add_option("--pred", o.pred, "Export these predictions' masks (their union per sample) instead of the GT");
    sub->add_option("--out", o.out, "Output folder (created if missing)")->required();
    sub->add_option("--format", o.format, "coco (instances.json, compressed RLE), png (masks/*.png + instructions.jsonl), easyr1 (train.jsonl), reasonaff (reasonaff.jsonl)")
        ->required()
        ->check(CLI::IsMember({"coco", "png", "easyr1", "reasonaff"}));
    sub->add_option("--decisions", o.decisions,
                    "Review decisions journal (default: DATA/review/decisions.jsonl when it exists: the export is then the curated "
                    "selection); 'none' ignores it");
    sub->add_flag("--copy-images", o.copy_images, "Copy the images into OUT/images instead of linking them");
    sub->add_flag("--no-images", o.no_images, "Do not write OUT/images (the files still name images/<path>)");
    sub->add_flag("--overwrite", o.overwrite, "Replace an export already in --out");
    sub->add_flag("--skip-bad", o.skip_bad, "Report bad dataset/prediction lines and go on instead of failing");
    sub->add_flag("--quiet", o.quiet, "No progress on stderr");
    sub->add_option("--list-problems", c->list, "How many problems to list on stderr (all go to OUT/export.json)");
    sub->callback([c, &exit_code] { exit_code = run_export(*c); });
}

}  // namespace aff::cli
