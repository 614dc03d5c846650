#include "io/dataset_io.h"
#include "io/mask_file.h"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "aff/image.h"
#include "io/files.h"

namespace aff::native {

namespace {
error at(error e, const std::string& file, int64_t line) {
    e.file = file;
    e.line = line;
    return e;
}
}  // namespace

result<dataset> dataset_load(const std::string& dir, const load_options& opt) {
    if (!dir_exists(dir)) {
        error e = make_error(errc::io_error, "dataset folder not found (expected a folder with samples.jsonl)");
        e.file = dir;
        return e;
    }
    const std::string manifest = path_join(dir, "dataset.json");
    if (file_exists(manifest)) {
        result<std::string> text = file_read(manifest);
        if (!text) return text.error();
        auto j = nlohmann::json::parse(*text, nullptr, false);
        if (j.is_discarded() || !j.is_object()) {
            error e = make_error(errc::parse_error, "dataset.json is not a JSON object");
            e.file = manifest;
            return e;
        }
        if (j.contains("version") && j["version"].is_number_integer() &&
            j["version"].get<int>() > dataset_format_version) {
            error e = make_error(errc::unsupported, "dataset format version " + std::to_string(j["version"].get<int>()) +
                                                        " is newer than this tool's (" +
                                                        std::to_string(dataset_format_version) + "): update affordance");
            e.file = manifest;
            return e;
        }
    }
    const std::string path = path_join(dir, "samples.jsonl");
    if (!file_exists(path)) {
        error e =
            make_error(errc::io_error,
                       "this folder has no samples.jsonl, so it is not a dataset folder: point --data at "
                       "the folder that holds samples.jsonl, or make one with `affordance import` "
                       "(or tools/hf_to_dataset.py for ReasonAff)");
        e.file = dir;
        return e;
    }
    result<std::string> text = file_read(path);
    if (!text) return text.error();
    dataset ds;
    ds.dir = dir;
    error failure;
    bool failed = false;
    for_each_line(*text, [&](int64_t line_no, std::string_view line) {
        ++ds.report.lines;
        result<sample> s = sample_parse(line);
        error problem;
        bool bad = false;
        if (!s) {
            problem = at(s.error(), path, line_no);
            bad = true;
        } else if (ds.index.count(s->id)) {
            problem = at(make_error(errc::duplicate_id, "sample id '" + s->id + "' appears twice (first on line " +
                                                            std::to_string(ds.index[s->id] + 1) + " of the kept samples)", "id"),
                         path, line_no);
            bad = true;
        }
        if (bad) {
            if (!opt.skip_bad) {
                failure = problem;
                failed = true;
                return false;
            }
            ++ds.report.skipped;
            ds.report.problems.push_back(problem);
            return true;
        }
        ds.index[s->id] = ds.samples.size();
        ds.samples.push_back(std::move(s.value()));
        ++ds.report.loaded;
        return true;
    });
    if (failed) return failure;
    return ds;
}

void print_load_hint(const error& e) {
    if (e.line > 0) std::fprintf(stderr, "fix the line, or pass --skip-bad to report bad lines and go on\n");
}

result<std::vector<rle>> dataset_gt_parts(const dataset& ds, const sample& s) {
    std::vector<rle> parts;
    for (size_t i = 0; i < s.gt_masks.size(); ++i) {
        const mask_ref& m = s.gt_masks[i];
        if (m.inline_rle) {
            parts.push_back(*m.inline_rle);
            continue;
        }
        const std::string file = path_join(ds.dir, m.png_path);
        result<mask> mk = mask_file_read(file);  // the one rule of aff/image.h (> 0, or >= 128 for JPEG)
        if (!mk) {
            error e = mk.error();
            e.message += " (GT mask of sample '" + s.id + "')";
            return e;
        }
        if (mk->width() != s.width || mk->height() != s.height) {
            error e = make_error(errc::size_mismatch, "mask is " + std::to_string(mk->width()) + "x" +
                                                          std::to_string(mk->height()) + " but sample '" + s.id +
                                                          "' is " + std::to_string(s.width) + "x" + std::to_string(s.height));
            e.file = file;
            return e;
        }
        parts.push_back(rle_encode(mk->view()));
    }
    return parts;
}

result<rle> dataset_gt_union(const dataset& ds, const sample& s) {
    result<std::vector<rle>> parts = dataset_gt_parts(ds, s);
    if (!parts) return parts.error();
    if (parts->empty()) return rle_empty(s.height, s.width);
    return rle_merge(*parts);
}

result<heatmap> dataset_gt_heatmap(const dataset& ds, const sample& s) {
    if (!s.gt_heatmap.empty()) {
        const std::string file = path_join(ds.dir, s.gt_heatmap);
        result<std::string> bytes = file_read(file);
        if (!bytes) return bytes.error();
        result<heatmap> h = image_decode_heatmap(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size());
        if (!h) {
            error e = h.error();
            e.file = file;
            return e;
        }
        if (h->width != s.width || h->height != s.height) {
            error e = make_error(errc::size_mismatch, "heat map is " + std::to_string(h->width) + "x" +
                                                          std::to_string(h->height) + " but sample '" + s.id + "' is " +
                                                          std::to_string(s.width) + "x" + std::to_string(s.height));
            e.file = file;
            return e;
        }
        return h;
    }
    result<rle> u = dataset_gt_union(ds, s);
    if (!u) return u.error();
    mask m = rle_to_mask(*u);
    heatmap h = heatmap_from_mask(m.view());
    for (double& v : h.values) v *= 255.0;
    return h;
}

result<prediction_set> predictions_load(const std::string& path, const dataset* ds, const load_options& opt) {
    result<std::string> text = file_read(path);
    if (!text) return text.error();
    prediction_set ps;
    ps.path = path;
    error failure;
    bool failed = false;
    for_each_line(*text, [&](int64_t line_no, std::string_view line) {
        ++ps.report.lines;
        result<prediction> p = prediction_parse(line);
        error problem;
        bool bad = false;
        if (!p) {
            problem = at(p.error(), path, line_no);
            bad = true;
        } else if (ds && !ds->index.count(p->id)) {
            problem = at(make_error(errc::unknown_id, "prediction for id '" + p->id +
                                                          "', which the dataset does not have (wrong --data?)", "id"),
                         path, line_no);
            bad = true;
        } else if (ps.index.count(p->id)) {
            problem = at(make_error(errc::duplicate_id, "a second prediction for id '" + p->id + "' (first on line " +
                                                            std::to_string(ps.line_of[ps.index[p->id]]) + ")", "id"),
                         path, line_no);
            bad = true;
        }
        if (bad) {
            if (!opt.skip_bad) {
                failure = problem;
                failed = true;
                return false;
            }
            ++ps.report.skipped;
            ps.report.problems.push_back(problem);
            return true;
        }
        ps.index[p->id] = ps.preds.size();
        ps.line_of.push_back(line_no);
        ps.preds.push_back(std::move(p.value()));
        ++ps.report.loaded;
        return true;
    });
    if (failed) return failure;
    return ps;
}

}  // namespace aff::native
