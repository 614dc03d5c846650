#include "aff/metrics.h"

#include <string>

namespace aff {

const char* empty_both_name(empty_both_rule r) {
    switch (r) {
        case empty_both_rule::zero: return "zero";
        case empty_both_rule::drop: return "drop";
        case empty_both_rule::one: return "one";
    }
    return "zero";
}

result<empty_both_rule> empty_both_from_name(std::string_view name) {
    if (name == "zero") return empty_both_rule::zero;
    if (name == "drop") return empty_both_rule::drop;
    if (name == "one") return empty_both_rule::one;
    return make_error(errc::invalid_argument,
                      "unknown empty-both rule '" + std::string(name) + "': use zero, drop or one");
}

const std::array<double, 10>& p50_95_thresholds() {
    // numpy's arange fills start + i * delta with delta = (start + step) - start.
    // ref: Affordance-R1 evaluation_scripts/calculate_iou.py, np.arange(0.5, 0.96, 0.05).
    static const std::array<double, 10> t = [] {
        std::array<double, 10> a{};
        const double start = 0.5, delta = (0.5 + 0.05) - 0.5;
        for (int i = 0; i < 10; ++i) a[size_t(i)] = start + double(i) * delta;
        return a;
    }();
    return t;
}

double sample_iou(const sample_overlap& s, empty_both_rule rule) {
    if (s.missing) return 0.0;  // a missing prediction is IoU 0 under every rule, even with an empty GT
    if (s.union_ == 0) return rule == empty_both_rule::one ? 1.0 : 0.0;
    return double(s.intersection) / double(s.union_);
}

seg_metrics seg_metrics_compute(const std::vector<sample_overlap>& samples, empty_both_rule rule) {
    seg_metrics m;
    m.rule = rule;
    const auto& th = p50_95_thresholds();
    double sum_iou = 0;
    int64_t above[10] = {};
    int64_t above50 = 0;
    for (const sample_overlap& s : samples) {
        if (s.missing) ++m.missing;
        if (s.union_ == 0 && !s.missing) {
            ++m.empty_both;
            if (rule == empty_both_rule::drop) continue;
        }
        ++m.count;
        double iou = sample_iou(s, rule);
        sum_iou += iou;
        m.sum_intersection += s.intersection;
        m.sum_union += s.union_;
        above50 += iou > 0.5;
        for (int i = 0; i < 10; ++i) above[i] += iou > th[size_t(i)];
    }
    if (m.count > 0) {
        const double n = double(m.count);
        m.giou = sum_iou / n;
        m.p50 = double(above50) / n;
        double acc = 0;
        for (int i = 0; i < 10; ++i) acc += double(above[i]) / n;  // mean of per-threshold fractions
        m.p50_95 = acc / 10.0;
    }
    m.ciou = m.sum_union > 0 ? double(m.sum_intersection) / double(m.sum_union) : 0.0;
    return m;
}

}  // namespace aff
