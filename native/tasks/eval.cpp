#include "tasks/eval.h"

#include <atomic>
#include <cmath>
#include <optional>

#include "aff/eval.h"
#include "aff/heatmap.h"
#include "aff/rle.h"
#include "io/dataset_io.h"
#include "io/files.h"
#include "tasks/parallel.h"

namespace aff::tasks {

namespace {

struct sample_result {
    sample_overlap ov;
    uint64_t gt_area = 0, pred_area = 0;
    bool has_error = false;
    error err;
    bool heat_done = false;
    heat_metrics heat;
};

// Emits the error and returns it (the failure path of every step below).
error fail(progress& p, const error& e, bool usage = false) {
    p.error(e);
    if (usage) p.usage_failure();
    return e;
}

// Loads the dataset and the predictions; an empty one is an error unless allow_empty.
result<std::pair<native::dataset, native::prediction_set>> eval_load(const eval_options& o, progress& p) {
    native::load_options lo;
    lo.skip_bad = o.skip_bad;
    result<native::dataset> ds = native::dataset_load(o.data, lo);
    if (!ds) {
        fail(p, ds.error());
        p.load_hint(ds.error());
        return ds.error();
    }
    result<native::prediction_set> ps = native::predictions_load(o.pred, &ds.value(), lo);
    if (!ps) {
        fail(p, ps.error());
        p.load_hint(ps.error());
        return ps.error();
    }
    for (const error& e : ds->report.problems) p.skipped(e);
    for (const error& e : ps->report.problems) p.skipped(e);
    // An empty dataset or predictions file gives metrics that mean nothing (all 0): say so.
    if (ds->samples.empty() || ps->preds.empty()) {
        const std::string what =
            ds->samples.empty() ? "the dataset " + o.data + " has no samples: there is nothing to score"
                                : "the predictions file " + o.pred +
                                      " has no predictions: every sample would " + "count as missing (IoU 0)";
        if (!o.allow_empty) {
            p.emit(progress::kind::error, "error: " + what + "\n");
            p.emit(progress::kind::hint, "check --data and --pred (pass --allow-empty to score it anyway)\n");
            return make_error(errc::invalid_argument, what);
        }
        p.emit(progress::kind::warning, "warning: " + what + "\n");
    }
    return std::make_pair(std::move(ds.value()), std::move(ps.value()));
}

// Scores one sample (mask overlap, and the heat-map metrics when asked).
void eval_one(const eval_options& o, const native::dataset& ds, const native::prediction_set& ps,
              const std::optional<heat_protocol>& heat, size_t i, sample_result& r,
              std::atomic<int64_t>& skipped_in_eval, progress& p) {
    const sample& s = ds.samples[i];
    result<std::vector<rle>> gt = native::dataset_gt_parts(ds, s);
    if (!gt) {
        r.has_error = true;
        r.err = gt.error();
        return;
    }
    auto it = ps.index.find(s.id);
    const prediction* pr = it != ps.index.end() ? &ps.preds[it->second] : nullptr;
    result<sample_eval> ev = eval_sample(s, *gt, pr);
    if (!ev && pr) {
        error e = ev.error();
        e.file = o.pred;
        e.line = ps.line_of[it->second];
        if (o.skip_bad) {  // report it, count the line as skipped and the sample as missing
            p.skipped(e);
            ++skipped_in_eval;
            ev = eval_sample(s, *gt, nullptr);
        } else {
            r.has_error = true;
            r.err = std::move(e);
            return;
        }
    }
    if (!ev) {
        r.has_error = true;
        r.err = ev.error();
        return;
    }
    r.ov = ev->overlap;
    r.gt_area = ev->gt_area;
    r.pred_area = ev->pred_area;
    if (!heat) return;
    if (status st = rle_check_decodable(s.height, s.width, "sample '" + s.id + "' (heat maps decode it)");
        !st) {
        r.has_error = true;
        r.err = st.error();
        r.err.file = native::path_join(o.data, "samples.jsonl");
        return;
    }
    result<heatmap> g = native::dataset_gt_heatmap(ds, s);
    if (!g) {
        r.has_error = true;
        r.err = g.error();
        return;
    }
    // a missing prediction is an all-zero map
    heatmap pm = heatmap_from_mask(rle_to_mask(ev->pred_union).view());
    result<heat_metrics> hm = heat_metrics_compute(pm, *g, *heat);
    if (hm) {
        r.heat = *hm;
        r.heat_done = true;
    }
}

// The means of the heat-map metrics over the samples that have them.
void eval_heat_means(const std::vector<sample_result>& res, eval_report& rep) {
    for (const sample_result& r : res) {
        if (!r.heat_done) continue;
        ++rep.heat_count;
        rep.kld += r.heat.kld;
        rep.sim += r.heat.sim;
        rep.nss += r.heat.nss;
        if (std::isfinite(r.heat.nss))
            rep.nss_finite += r.heat.nss;
        else
            ++rep.nss_nan;
    }
    if (rep.heat_count) {
        rep.kld /= double(rep.heat_count);
        rep.sim /= double(rep.heat_count);
        rep.nss /= double(rep.heat_count);
    }
    if (rep.heat_count - rep.nss_nan > 0) rep.nss_finite /= double(rep.heat_count - rep.nss_nan);
}

nlohmann::ordered_json eval_json(const eval_options& o, const eval_report& r, int64_t predictions_read,
                                 int64_t skipped_lines) {
    const seg_metrics& m = r.metrics;
    nlohmann::ordered_json j;
    j["format"] = "affordance-studio/eval";
    j["version"] = 1;
    j["dataset"] = o.data;
    j["predictions"] = o.pred;
    j["count"] = m.count;
    j["missing"] = m.missing;
    j["empty_both"] = m.empty_both;
    j["empty_both_rule"] = empty_both_name(m.rule);
    j["gIoU"] = m.giou;
    j["cIoU"] = m.ciou;
    j["P50"] = m.p50;
    j["P50_95"] = m.p50_95;
    j["sum_intersection"] = m.sum_intersection;
    j["sum_union"] = m.sum_union;
    j["samples"] = r.samples;
    // predictions_read: the lines that were scored; skipped_lines: every line --skip-bad left out (bad
    // JSON, unknown or duplicate ids, and lines whose masks do not fit their sample).
    j["predictions_read"] = predictions_read;
    j["skipped_lines"] = skipped_lines;
    j["missing_ids"] = r.missing_ids;
    if (r.heat) {
        nlohmann::ordered_json h;
        h["protocol"] = r.heat_protocol;
        h["count"] = r.heat_count;
        h["KLD"] = r.kld;
        h["SIM"] = r.sim;
        if (std::isfinite(r.nss))
            h["NSS"] = r.nss;
        else
            h["NSS"] = nullptr;
        h["NSS_nan_samples"] = r.nss_nan;
        h["NSS_finite_mean"] = r.nss_finite;
        j["heatmap"] = h;
    }
    return j;
}

std::string eval_per_sample(const native::dataset& ds, const std::vector<sample_result>& res,
                            empty_both_rule rule) {
    std::string out;
    for (size_t i = 0; i < res.size(); ++i) {
        const sample_result& r = res[i];
        nlohmann::ordered_json l;
        l["id"] = ds.samples[i].id;
        l["intersection"] = r.ov.intersection;
        l["union"] = r.ov.union_;
        l["iou"] = sample_iou(r.ov, rule);
        l["gt_area"] = r.gt_area;
        l["pred_area"] = r.pred_area;
        l["missing"] = r.ov.missing;
        l["empty_both"] = r.ov.union_ == 0;
        if (r.heat_done) {
            l["kld"] = r.heat.kld;
            l["sim"] = r.heat.sim;
            if (std::isfinite(r.heat.nss))
                l["nss"] = r.heat.nss;
            else
                l["nss"] = nullptr;
        }
        out += l.dump();
        out += '\n';
    }
    return out;
}

}  // namespace

result<eval_report> eval_run(const eval_options& o, progress& p) {
    result<empty_both_rule> rule = empty_both_from_name(o.empty_both);
    if (!rule) return fail(p, rule.error(), true);
    std::optional<heat_protocol> heat;
    if (!o.heatmap.empty()) {
        result<heat_protocol> hp = heat_protocol_from_name(o.heatmap);
        if (!hp) return fail(p, hp.error(), true);
        heat = *hp;
    }
    auto loaded = eval_load(o, p);
    if (!loaded) return loaded.error();
    const native::dataset& ds = loaded->first;
    const native::prediction_set& ps = loaded->second;

    const size_t n = ds.samples.size();
    std::vector<sample_result> res(n);
    std::atomic<int64_t> skipped_in_eval{0};  // lines --skip-bad left out here (size mismatch, ...)
    parallel_for(n, o.threads, [&](size_t i) { eval_one(o, ds, ps, heat, i, res[i], skipped_in_eval, p); });
    for (const sample_result& r : res)
        if (r.has_error) return fail(p, r.err);

    eval_report rep;
    std::vector<sample_overlap> ovs;
    ovs.reserve(n);
    for (const sample_result& r : res) ovs.push_back(r.ov);
    rep.metrics = seg_metrics_compute(ovs, *rule);
    rep.samples = n;
    for (size_t i = 0; i < n; ++i)
        if (res[i].ov.missing) rep.missing_ids.push_back(ds.samples[i].id);
    if (heat) {
        rep.heat = true;
        rep.heat_protocol = heat_protocol_name(*heat);
        eval_heat_means(res, rep);
    }
    rep.json = eval_json(o, rep, int64_t(ps.preds.size()) - skipped_in_eval.load(),
                         ds.report.skipped + ps.report.skipped + skipped_in_eval.load());
    if (!o.per_sample_out.empty()) rep.per_sample = eval_per_sample(ds, res, rep.metrics.rule);
    return rep;
}

status eval_write(const eval_options& o, const eval_report& r) {
    if (!o.json_out.empty() && o.json_out != "-") {
        status w = native::file_write_atomic(o.json_out, r.json.dump(2) + "\n");
        if (!w) return w;
    }
    if (!o.per_sample_out.empty()) return native::file_write_atomic(o.per_sample_out, r.per_sample);
    return ok();
}

}  // namespace aff::tasks
