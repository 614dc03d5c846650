// validate.cpp - the validate task (tasks/validate.h; `affordance validate` is cli/validate_cmd.cpp):
// checks a dataset folder (format v1, docs/formats.md) and prints a summary a
// person can act on: each kind of problem with its count, its first few lines/ids, and what to do.
//
// Errors (exit 1): lines that do not parse (bad JSON, missing fields, invalid RLE, mask sizes that
// differ from the sample), duplicate ids, missing or unreadable images, images whose size (read from
// the file header, not decoded) differs from the sample's width/height, missing or unreadable PNG
// masks and heat maps (or ones of the wrong size), boxes and points outside the image (or inverted
// boxes). Warnings (exit 0): empty GT masks, samples without any GT.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "tasks/validate.h"

#include "aff/dataset.h"
#include "aff/image.h"
#include "aff/rle.h"
#include "importers/walk.h"
#include "io/files.h"
#include "io/mask_file.h"

namespace aff::tasks {

namespace {

using ojson = nlohmann::ordered_json;

enum class severity { error, warning };

// The kinds of problem, in the order the summary prints them, with what to do about each.
struct kind_info {
    const char* key;
    const char* title;
    severity sev;
    const char* todo;
};
const kind_info kinds[] = {
    {"bad_line", "lines that do not parse", severity::error,
     "fix the JSON or the named field on each line (docs/formats.md lists the fields)"},
    {"invalid_rle", "invalid RLE masks", severity::error,
     "re-encode the mask: its counts must sum to H*W (pycocotools' mask.encode on a Fortran-order uint8 "
     "array, or `affordance mask to-rle`)"},
    {"mask_size", "masks whose size differs from the sample", severity::error,
     "a mask must be the image's size [H, W]: re-export it at the image's resolution, or fix the sample's "
     "width/height"},
    {"duplicate_id", "duplicate ids", severity::error,
     "give each sample a unique id (the later line with the same id is ignored)"},
    {"missing_image", "missing images", severity::error,
     "the 'image' path is relative to the dataset folder: copy the file there or fix the path"},
    {"unreadable_image", "unreadable images", severity::error,
     "the file is not an image stb_image reads (PNG, JPEG, BMP...), or is truncated: re-export it"},
    {"image_size", "image size mismatches", severity::error,
     "the sample's width/height must be the image's: fix them in samples.jsonl (or re-import), or replace "
     "the image"},
    {"unreadable_mask", "missing or unreadable PNG masks", severity::error,
     "gt.masks paths are relative to the dataset folder: restore the PNG or fix the path"},
    {"unreadable_heatmap", "missing, unreadable or mis-sized heat maps", severity::error,
     "gt.heatmap is a PNG of the image's size relative to the dataset folder: restore it or fix the path"},
    {"box_outside", "boxes outside the image (or inverted)", severity::error,
     "boxes are [x1, y1, x2, y2] inclusive, 0 <= x1 <= x2 <= W-1, 0 <= y1 <= y2 <= H-1, original pixels: "
     "re-run `affordance derive`, or map 840-space boxes back first"},
    {"point_outside", "points outside the image", severity::error,
     "points are [x, y] with 0 <= x <= W-1, 0 <= y <= H-1 in original pixels: re-run `affordance derive`"},
    {"empty_mask", "empty GT masks", severity::warning,
     "an empty mask has no box or point and scores IoU 0 against any prediction: remove the sample or fix "
     "its mask"},
    {"no_gt", "samples without any GT mask or heat map", severity::warning,
     "fine for training-only data with boxes; eval counts them as empty GT"},
};

struct problem {
    std::string kind;
    std::string where;  // "samples.jsonl:12 'id': ..."
};

std::string kind_of(errc c) {
    switch (c) {
        case errc::invalid_rle:
            return "invalid_rle";
        case errc::size_mismatch:
            return "mask_size";
        case errc::duplicate_id:
            return "duplicate_id";
        default:
            return "bad_line";
    }
}

std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

// Checks of one parsed sample that touch files.
std::vector<problem> check_sample(const std::string& dir, const sample& s, const std::string& at) {
    std::vector<problem> out;
    auto add = [&](const char* kind, const std::string& what) {
        out.push_back({kind, at + " '" + s.id + "': " + what});
    };
    const std::string image = native::path_join(dir, s.image);
    if (!native::file_exists(image)) {
        add("missing_image", s.image + " not found");
    } else if (result<extent> sz = native::walk::probe_image_file(image); !sz) {
        add("unreadable_image", s.image + ": " + sz.error().message);
    } else if (sz->width != s.width || sz->height != s.height) {
        add("image_size", s.image + " is " + std::to_string(sz->width) + "x" + std::to_string(sz->height) +
                              ", the sample says " + std::to_string(s.width) + "x" +
                              std::to_string(s.height));
    }
    bool any_empty = false;
    for (size_t k = 0; k < s.gt_masks.size(); ++k) {
        const mask_ref& m = s.gt_masks[k];
        if (m.inline_rle) {
            if (rle_area(*m.inline_rle) == 0) any_empty = true;
            continue;
        }
        const std::string file = native::path_join(dir, m.png_path);
        if (!native::file_exists(file)) {
            add("unreadable_mask", "gt.masks[" + std::to_string(k) + "] " + m.png_path + " not found");
            continue;
        }
        result<mask> mk = native::mask_file_read(file);  // the one rule of aff/image.h
        if (!mk) {
            add("unreadable_mask",
                "gt.masks[" + std::to_string(k) + "] " + m.png_path + ": " + mk.error().message);
            continue;
        }
        if (mk->width() != s.width || mk->height() != s.height) {
            add("mask_size", "gt.masks[" + std::to_string(k) + "] " + m.png_path + " is " +
                                 std::to_string(mk->width()) + "x" + std::to_string(mk->height()) +
                                 ", the sample " + std::to_string(s.width) + "x" + std::to_string(s.height));
            continue;
        }
        if (mask_area(mk->view()) == 0) any_empty = true;
    }
    if (any_empty) add("empty_mask", "a GT mask has no foreground pixel");
    if (s.gt_masks.empty() && s.gt_heatmap.empty()) add("no_gt", "no gt.masks and no gt.heatmap");
    if (!s.gt_heatmap.empty()) {
        const std::string file = native::path_join(dir, s.gt_heatmap);
        result<std::string> bytes = native::file_read(file);
        if (!bytes) {
            add("unreadable_heatmap", s.gt_heatmap + " not found");
        } else if (result<extent> sz =
                       image_probe(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size());
                   !sz) {
            add("unreadable_heatmap", s.gt_heatmap + ": " + sz.error().message);
        } else if (sz->width != s.width || sz->height != s.height) {
            add("unreadable_heatmap", s.gt_heatmap + " is " + std::to_string(sz->width) + "x" +
                                          std::to_string(sz->height) + ", the sample " +
                                          std::to_string(s.width) + "x" + std::to_string(s.height));
        }
    }
    const double xmax = s.width - 1, ymax = s.height - 1;
    for (size_t k = 0; k < s.gt_boxes.size(); ++k) {
        const box& b = s.gt_boxes[k];
        const bool inside = b.x1 >= 0 && b.y1 >= 0 && b.x2 <= xmax && b.y2 <= ymax;
        const bool ordered = b.x1 <= b.x2 && b.y1 <= b.y2;
        if (!inside || !ordered)
            add("box_outside", "gt.boxes[" + std::to_string(k) + "] [" + fmt(b.x1) + ", " + fmt(b.y1) + ", " +
                                   fmt(b.x2) + ", " + fmt(b.y2) + "] " + (ordered ? "" : "is inverted ") +
                                   (inside ? ""
                                           : "leaves the " + std::to_string(s.width) + "x" +
                                                 std::to_string(s.height) + " image"));
    }
    for (size_t k = 0; k < s.gt_points.size(); ++k) {
        const point& p = s.gt_points[k];
        if (!(p.x >= 0 && p.y >= 0 && p.x <= xmax && p.y <= ymax))
            add("point_outside", "gt.points[" + std::to_string(k) + "] [" + fmt(p.x) + ", " + fmt(p.y) +
                                     "] leaves the " + std::to_string(s.width) + "x" +
                                     std::to_string(s.height) + " image");
    }
    return out;
}

// Emits a failure that is printed as it is (no position or code) and returns it.
error fail_plain(progress& p, errc code, const std::string& what) {
    p.emit(progress::kind::error, "error: " + what + "\n");
    return make_error(code, what);
}

struct parsed {
    sample s;
    int64_t line;
};

// Parses dataset.json and samples.jsonl: the samples that parse, and the problems of those that do not.
status validate_parse(const validate_options& o, progress& p, std::vector<parsed>& samples,
                      std::vector<problem>& problems, int64_t& lines) {
    if (!native::dir_exists(o.data))
        return fail_plain(p, errc::io_error,
                          o.data + ": dataset folder not found (expected a folder with samples.jsonl)");
    const std::string manifest = native::path_join(o.data, "dataset.json");
    if (native::file_exists(manifest)) {
        result<std::string> text = native::file_read(manifest);
        auto j = text ? nlohmann::json::parse(*text, nullptr, false) : nlohmann::json();
        if (!text || j.is_discarded() || !j.is_object()) {
            problems.push_back({"bad_line", "dataset.json: not a JSON object"});
        } else if (j.contains("version") && j["version"].is_number_integer() &&
                   j["version"].get<int>() > dataset_format_version) {
            return fail_plain(p, errc::unsupported,
                              manifest + ": dataset format version " +
                                  std::to_string(j["version"].get<int>()) + " is newer than this tool's (" +
                                  std::to_string(dataset_format_version) + "): update affordance");
        }
    }
    const std::string path = native::path_join(o.data, "samples.jsonl");
    result<std::string> text = native::file_read(path);
    if (!text) {
        p.error(text.error());
        p.emit(progress::kind::hint,
               "a dataset folder holds samples.jsonl (docs/formats.md); `affordance import` writes one\n");
        return text.error();
    }
    std::map<std::string, int64_t> first_line;
    native::for_each_line(*text, [&](int64_t line_no, std::string_view line) {
        ++lines;
        result<sample> s = sample_parse(line);
        if (!s) {
            error e = s.error();
            e.file = "samples.jsonl";
            e.line = line_no;
            problems.push_back({kind_of(e.code), error_string(e)});
            return true;
        }
        if (auto it = first_line.find(s->id); it != first_line.end()) {
            problems.push_back({"duplicate_id", "samples.jsonl:" + std::to_string(line_no) + " id '" + s->id +
                                                    "' is already on line " + std::to_string(it->second)});
            return true;
        }
        first_line[s->id] = line_no;
        samples.push_back({std::move(s.value()), line_no});
        return true;
    });
    return ok();
}

// The file checks of every sample, on worker threads (one worker per 8 samples at most); the problems in
// sample order.
void validate_check(const validate_options& o, const std::vector<parsed>& samples,
                    std::vector<problem>& problems) {
    std::vector<std::vector<problem>> per(samples.size());
    const unsigned threads =
        o.threads > 0 ? unsigned(o.threads) : std::max(1u, std::thread::hardware_concurrency());
    std::atomic<size_t> next{0};
    std::exception_ptr
        first;  // an exception in a worker is rethrown after the join (main's handler reports it)
    std::mutex first_mu;
    auto worker = [&] {
        try {
            for (size_t i; (i = next.fetch_add(1)) < samples.size();)
                per[i] =
                    check_sample(o.data, samples[i].s, "samples.jsonl:" + std::to_string(samples[i].line));
        } catch (...) {
            std::lock_guard<std::mutex> lk(first_mu);
            if (!first) first = std::current_exception();
            next = samples.size();
        }
    };
    std::vector<std::thread> pool;
    for (unsigned k = 1; k < std::min<size_t>(threads, std::max<size_t>(1, samples.size() / 8)); ++k)
        pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    if (first) std::rethrow_exception(first);
    for (auto& v : per) problems.insert(problems.end(), v.begin(), v.end());
}

}  // namespace

result<validate_report> validate_run(const validate_options& o, progress& p) {
    std::vector<parsed> samples;
    std::vector<problem> problems;
    validate_report r;
    if (status st = validate_parse(o, p, samples, problems, r.lines); !st) return st.error();
    validate_check(o, samples, problems);
    r.samples = samples.size();

    std::map<std::string, std::vector<const problem*>> by_kind;
    for (const problem& q : problems) by_kind[q.kind].push_back(&q);
    r.json = ojson::object();
    r.json["format"] = "affordance-studio/validate";
    r.json["version"] = 1;
    r.json["dataset"] = o.data;
    r.json["lines"] = r.lines;
    r.json["samples"] = r.samples;
    ojson jp = ojson::array();
    for (severity sev : {severity::error, severity::warning}) {
        for (const kind_info& k : kinds) {
            if (k.sev != sev) continue;
            auto it = by_kind.find(k.key);
            if (it == by_kind.end()) continue;
            validate_group g{k.key, k.title, k.todo, sev == severity::error, {}};
            for (const problem* q : it->second) g.where.push_back(q->where);
            (g.error ? r.errors : r.warnings) += int64_t(g.where.size());
            ojson entry = ojson::object();
            entry["kind"] = k.key;
            entry["severity"] = g.error ? "error" : "warning";
            entry["count"] = g.where.size();
            ojson ex = ojson::array();
            for (size_t i = 0; i < g.where.size() && int(i) < o.examples; ++i) ex.push_back(g.where[i]);
            entry["examples"] = ex;
            entry["todo"] = k.todo;
            jp.push_back(entry);
            r.groups.push_back(std::move(g));
        }
    }
    r.json["errors"] = r.errors;
    r.json["warnings"] = r.warnings;
    r.json["problems"] = jp;
    return r;
}

}  // namespace aff::tasks
