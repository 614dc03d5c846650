// engine_api.cpp - the engine's evaluation core exposed to JavaScript (embind).
//
//   const E = await createAffordanceEngine();
//   E.rleOverlap("52203", "52203", 4, 4)   // {intersection: 4, union: 4, ok: true, error: ""}
//   E.segMetrics(JSON.stringify([[50,100,false],[0,40,false]]), "zero")  // JSON text
#include <emscripten/bind.h>

#include <nlohmann/json.hpp>
#include <map>
#include <string>
#include <vector>

#include "aff/dataset.h"
#include "aff/eval.h"
#include "aff/metrics.h"
#include "aff/rle.h"

namespace {

emscripten::val overlap_strings(const std::string& a, const std::string& b, int height, int width) {
    emscripten::val out = emscripten::val::object();
    aff::result<aff::rle> ra = aff::rle_from_string(a, height, width);
    aff::result<aff::rle> rb = aff::rle_from_string(b, height, width);
    if (!ra || !rb) {
        out.set("ok", false);
        out.set("error", aff::error_string(!ra ? ra.error() : rb.error()));
        return out;
    }
    aff::overlap o = aff::rle_overlap(*ra, *rb);
    out.set("ok", true);
    out.set("error", std::string());
    out.set("intersection", double(o.intersection));
    out.set("union", double(o.union_));
    return out;
}

// samples_json: [[I, U, missing], ...]; returns the metrics as JSON text (or {"error": ...}).
std::string seg_metrics_json(const std::string& samples_json, const std::string& rule_name) {
    nlohmann::json in = nlohmann::json::parse(samples_json, nullptr, false);
    nlohmann::ordered_json out;
    aff::result<aff::empty_both_rule> rule = aff::empty_both_from_name(rule_name);
    if (!rule) {
        out["error"] = aff::error_string(rule.error());
        return out.dump();
    }
    if (!in.is_array()) {
        out["error"] = "expected a JSON array of [intersection, union, missing]";
        return out.dump();
    }
    std::vector<aff::sample_overlap> v;
    for (const auto& e : in) {
        if (!e.is_array() || e.size() < 2 || !e[0].is_number_unsigned() || !e[1].is_number_unsigned()) {
            out["error"] = "each sample must be [intersection, union, missing]";
            return out.dump();
        }
        aff::sample_overlap s;
        s.intersection = e[0].get<uint64_t>();
        s.union_ = e[1].get<uint64_t>();
        s.missing = e.size() > 2 && e[2].is_boolean() && e[2].get<bool>();
        v.push_back(s);
    }
    aff::seg_metrics m = aff::seg_metrics_compute(v, *rule);
    out["count"] = m.count;
    out["missing"] = m.missing;
    out["empty_both"] = m.empty_both;
    out["empty_both_rule"] = aff::empty_both_name(m.rule);
    out["gIoU"] = m.giou;
    out["cIoU"] = m.ciou;
    out["P50"] = m.p50;
    out["P50_95"] = m.p50_95;
    return out.dump();
}

std::string rle_encode_bytes(const std::string& rowmajor, int height, int width) {
    if (rowmajor.size() != size_t(height) * size_t(width)) return std::string();
    aff::mask_view v(reinterpret_cast<const uint8_t*>(rowmajor.data()), width, height);
    return aff::rle_to_string(aff::rle_encode(v));
}

// In-memory evaluation of a samples.jsonl text against a predictions JSONL text (inline RLE GT only:
// the page fetches PNG masks itself). Returns {"metrics": {...}, "per_sample": [[id, I, U, missing]...]}
// or {"error": "..."} naming the line.
std::string eval_jsonl(const std::string& samples_text, const std::string& preds_text, const std::string& rule_name) {
    nlohmann::ordered_json out;
    auto fail = [&](aff::error e, const char* file, int64_t line) {
        e.file = file;
        e.line = line;
        out["error"] = aff::error_string(e);
        return out.dump();
    };
    aff::result<aff::empty_both_rule> rule = aff::empty_both_from_name(rule_name);
    if (!rule) return fail(rule.error(), "", 0);
    auto lines = [](const std::string& text) {
        std::vector<std::pair<int64_t, std::string>> v;
        size_t pos = 0;
        int64_t n = 0;
        while (pos <= text.size()) {
            size_t nl = text.find('\n', pos);
            std::string l = text.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos);
            ++n;
            if (!l.empty() && l.back() == '\r') l.pop_back();
            if (l.find_first_not_of(" \t") != std::string::npos) v.emplace_back(n, l);
            if (nl == std::string::npos) break;
            pos = nl + 1;
        }
        return v;
    };
    std::vector<aff::prediction> preds;
    std::map<std::string, size_t> index;
    for (auto& [n, l] : lines(preds_text)) {
        aff::result<aff::prediction> p = aff::prediction_parse(l);
        if (!p) return fail(p.error(), "predictions", n);
        index[p->id] = preds.size();
        preds.push_back(std::move(p.value()));
    }
    std::vector<aff::sample_overlap> ovs;
    nlohmann::ordered_json per = nlohmann::ordered_json::array();
    for (auto& [n, l] : lines(samples_text)) {
        aff::result<aff::sample> s = aff::sample_parse(l);
        if (!s) return fail(s.error(), "samples.jsonl", n);
        std::vector<aff::rle> gt;
        for (const aff::mask_ref& m : s->gt_masks) {
            if (!m.inline_rle)
                return fail(aff::make_error(aff::errc::unsupported, "PNG GT masks are not read here; inline them as RLE", "gt.masks"),
                            "samples.jsonl", n);
            gt.push_back(*m.inline_rle);
        }
        auto it = index.find(s->id);
        aff::result<aff::sample_eval> ev = aff::eval_sample(*s, gt, it == index.end() ? nullptr : &preds[it->second]);
        if (!ev) return fail(ev.error(), "predictions", 0);
        ovs.push_back(ev->overlap);
        per.push_back({s->id, ev->overlap.intersection, ev->overlap.union_, ev->overlap.missing});
    }
    aff::seg_metrics m = aff::seg_metrics_compute(ovs, *rule);
    nlohmann::ordered_json j;
    j["count"] = m.count;
    j["missing"] = m.missing;
    j["empty_both"] = m.empty_both;
    j["empty_both_rule"] = aff::empty_both_name(m.rule);
    j["gIoU"] = m.giou;
    j["cIoU"] = m.ciou;
    j["P50"] = m.p50;
    j["P50_95"] = m.p50_95;
    out["metrics"] = j;
    out["per_sample"] = per;
    return out.dump();
}

}  // namespace

EMSCRIPTEN_BINDINGS(affordance_engine) {
    emscripten::function("rleOverlap", &overlap_strings);
    emscripten::function("segMetrics", &seg_metrics_json);
    emscripten::function("rleEncodeRowMajor", &rle_encode_bytes);
    emscripten::function("evalJsonl", &eval_jsonl);
}
