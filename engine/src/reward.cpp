// The Affordance-R1 reward. The `reference` and `vision_reasoner` profiles follow the Python of
// aff_r1.py / VisionReasoner operation by operation (which term swallows which error, what len()
// means for each JSON type, the order of float additions); `default` scores the same terms from the
// tolerant parser (response.h) with the quirks fixed. docs/reward.md is the user-facing account.
#include "aff/reward.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_set>

#include "json_lite.h"
#include "pytext.h"

namespace aff {

using detail::jnode;
using detail::json_doc;
using detail::jtype;

const char* reward_profile_name(reward_profile p) {
    switch (p) {
        case reward_profile::reference: return "reference";
        case reward_profile::default_profile: return "default";
        case reward_profile::vision_reasoner: return "vision-reasoner";
    }
    return "default";
}

result<reward_profile> reward_profile_from_name(std::string_view name) {
    if (name == "reference") return reward_profile::reference;
    if (name == "default") return reward_profile::default_profile;
    if (name == "vision-reasoner") return reward_profile::vision_reasoner;
    return make_error(errc::invalid_argument,
                      "unknown reward profile '" + std::string(name) + "': use reference, default or vision-reasoner");
}

reward_config reward_config_for(reward_profile p) {
    reward_config c;
    if (p == reward_profile::vision_reasoner) c.iou_threshold = 0.5;  // ref: VisionReasoner reward, IoU > 0.5
    return c;
}

namespace {

// ---------------------------------------------------------------------------------------------
// Python regex equivalents used by the reference.

bool starts_at(std::string_view s, size_t i, std::string_view t) { return s.size() >= i + t.size() && s.compare(i, t.size(), t) == 0; }

// End of `a` \s* `b` matched at i, or npos.
size_t match_tag_ws_tag(std::string_view s, size_t i, std::string_view a, std::string_view b) {
    if (!starts_at(s, i, a)) return std::string_view::npos;
    size_t k = i + a.size();
    while (k < s.size()) {
        size_t n = detail::py_space_len(s, k);
        if (!n) break;
        k += n;
    }
    return starts_at(s, k, b) ? k + b.size() : std::string_view::npos;
}

// Earliest end of `a`\s*`b` starting at or after `from` (and ending at or before `limit`), or npos.
size_t find_tag_ws_tag(std::string_view s, size_t from, size_t limit, std::string_view a, std::string_view b) {
    for (size_t i = s.find(a, from); i != std::string_view::npos; i = s.find(a, i + 1)) {
        size_t e = match_tag_ws_tag(s, i, a, b);
        if (e != std::string_view::npos) return e <= limit ? e : std::string_view::npos;
    }
    return std::string_view::npos;
}

// re.fullmatch(r"<think>.*?</think>\s*<rethink>.*?</rethink>\s*<answer>.*?</answer>", s, DOTALL)
// (with_rethink) or the VisionReasoner pattern without the rethink block. The lazy groups can take
// anything, so the full match exists iff the earliest usable separators fit between the fixed ends.
bool py_think_fullmatch(std::string_view s, bool with_rethink) {
    static constexpr std::string_view open = "<think>", close = "</answer>";
    if (s.size() < open.size() + close.size() || !starts_at(s, 0, open) || !starts_at(s, s.size() - close.size(), close))
        return false;
    const size_t limit = s.size() - close.size();
    if (!with_rethink) return find_tag_ws_tag(s, open.size(), limit, "</think>", "<answer>") != std::string_view::npos;
    size_t e1 = find_tag_ws_tag(s, open.size(), limit, "</think>", "<rethink>");
    if (e1 == std::string_view::npos) return false;
    return find_tag_ws_tag(s, e1, limit, "</rethink>", "<answer>") != std::string_view::npos;
}

// re.search(r'<answer>\s*(.*?)\s*</answer>', s, DOTALL).group(1), or false.
bool py_answer_group(std::string_view s, std::string_view& group) {
    size_t a = s.find("<answer>");
    if (a == std::string_view::npos) return false;
    size_t g0 = a + 8;
    while (g0 < s.size()) {
        size_t n = detail::py_space_len(s, g0);
        if (!n) break;
        g0 += n;
    }
    size_t q = s.find("</answer>", g0);
    if (q == std::string_view::npos) return false;
    size_t k = q;
    while (k > g0) {
        size_t n = detail::py_space_len_before(s.substr(0, k), k);
        if (!n || k - n < g0) break;
        k -= n;
    }
    group = s.substr(g0, k - g0);
    return true;
}

// Python's len() of a parsed JSON value; -1 where len() raises TypeError (numbers, bools, None).
int64_t py_len(const json_doc& d, const jnode& n) {
    switch (n.type) {
        case jtype::array:
        case jtype::object: return n.count;
        case jtype::string: return int64_t(detail::py_len(d.str(n)));
        default: return -1;
    }
}

// `needle in item` for the JSON types a list may hold: 1 true, 0 false, -1 TypeError.
int py_contains(const json_doc& d, const jnode& item, std::string_view needle) {
    switch (item.type) {
        case jtype::object: return d.find(item, needle) ? 1 : 0;
        case jtype::string: return d.str(item).find(needle) != std::string_view::npos ? 1 : 0;
        case jtype::array: {
            int found = 0;
            d.for_each(item, [&](const jnode& e) {
                if (e.type == jtype::string && d.str(e) == needle) found = 1;
            });
            return found;
        }
        default: return -1;
    }
}

bool is_number(const jnode& n) { return n.type == jtype::integer || n.type == jtype::number || n.type == jtype::boolean; }
double number_of(const jnode& n) {
    if (n.type == jtype::boolean) return n.b ? 1.0 : 0.0;
    return n.d;
}

// The elements of a JSON list as Python iterates `for item in data` (lists: elements; objects:
// their keys as strings; strings: characters). Only list and object iteration matter here.
template <class F>
void py_iterate(const json_doc& d, const jnode& n, F&& f) {
    d.for_each(n, f);
}

// ---------------------------------------------------------------------------------------------
// Reference terms.

// segmentation_format(): the per-item +1s of aff_r1.py, with Python's error behaviour: the loop
// stops at the first item that raises, keeping what it had summed.
double ref_answer_format(const json_doc& d, bool with_affordance) {
    const jnode& data = d.root();
    const int64_t cnt = py_len(d, data);
    if (cnt < 0) return 0.0;  // len() raised
    double total = 0.0;
    if (data.type == jtype::string) return 0.0;  // single characters contain none of the keys
    bool stop = false;
    auto item_reward = [&](const jnode* item, std::string_view key_text, bool is_key) {
        // is_key: iterating a dict yields its keys (strings).
        double cur = 0.0;
        auto contains = [&](std::string_view needle) -> int {
            if (is_key) return key_text.find(needle) != std::string_view::npos ? 1 : 0;
            return py_contains(d, *item, needle);
        };
        auto lookup_ok = [&](std::string_view key, uint32_t want) -> int {
            // item[key]: only dicts can be indexed by a string; anything else raises TypeError.
            if (is_key || item->type != jtype::object) return -1;
            const jnode* v = d.find(*item, key);
            return (v && v->type == jtype::array && v->count == want) ? 1 : 0;
        };
        int c = contains("bbox_2d");
        if (c < 0) return false;
        if (c) {
            int ok = lookup_ok("bbox_2d", 4);
            if (ok < 0) return false;
            cur += ok;
        }
        c = contains("point_2d");
        if (c < 0) return false;
        if (c) {
            int ok = lookup_ok("point_2d", 2);
            if (ok < 0) return false;
            cur += ok;
        }
        if (with_affordance) {
            c = contains("affordance");
            if (c < 0) return false;
            if (c) cur += 1.0;
        }
        total += cur / double(cnt);
        return true;
    };
    d.for_each(data, [&](const jnode& item) {
        if (stop) return;
        bool ok = data.type == jtype::object ? item_reward(nullptr, d.key(item), true) : item_reward(&item, {}, false);
        if (!ok) stop = true;
    });
    return total;
}

struct xy_list {
    std::vector<double> v;  // row-major, `width` numbers per entry
    int width = 0;
    size_t rows() const { return width ? v.size() / size_t(width) : 0; }
};

// [item[key] for item in data] (over ALL items: the comprehension runs before the cut), then
// np.array(...[:cut]): the first `cut` values must all be lists of one length `width` of numbers.
// Returns false where Python raises.
bool ref_extract(const json_doc& d, const jnode& data, std::string_view key, size_t cut, xy_list& out) {
    if (data.type != jtype::array) return false;  // dict -> str indices; str -> str indices; scalar -> not iterable
    bool ok = true;
    int width = -1;
    size_t index = 0;
    out.v.clear();
    d.for_each(data, [&](const jnode& item) {
        if (!ok) return;
        if (item.type != jtype::object) { ok = false; return; }
        const jnode* v = d.find(item, key);
        if (!v) { ok = false; return; }
        if (index++ >= cut) return;
        if (v->type != jtype::array) { ok = false; return; }
        if (width < 0) width = int(v->count);
        if (int(v->count) != width) { ok = false; return; }
        d.for_each(*v, [&](const jnode& e) {
            if (!is_number(e)) ok = false;
            else out.v.push_back(number_of(e));
        });
    });
    out.width = width < 0 ? 0 : width;
    return ok;
}

double ref_accuracy(const json_doc& pred, const json_doc& gt, const reward_config& cfg) {
    // The GT is read first: an unreadable GT scores 0 whatever the prediction.
    thread_local xy_list gb, gp, pb, pp;  // reused: no allocation per call once warm
    const size_t cut = size_t(std::max(cfg.max_items, 0));
    if (!ref_extract(gt, gt.root(), "bbox_2d", cut, gb) || !ref_extract(gt, gt.root(), "point_2d", cut, gp)) return 0.0;
    if (!ref_extract(pred, pred.root(), "bbox_2d", cut, pb) || !ref_extract(pred, pred.root(), "point_2d", cut, pp))
        return 0.0;
    size_t m = pred.root().count, n = gt.root().count;
    m = std::min(m, cut);
    n = std::min(n, cut);
    // np.array of an empty list has shape (0,): np.split(..., axis=1) raises.
    if (m == 0 || n == 0) return 0.0;
    if (pb.width != 4 || gb.width != 4) return 0.0;  // np.split(boxes, 4, axis=1) needs 4 columns
    // Points: (M,1,kp) - (1,N,kg) broadcasts when kp == kg or one of them is 1; points[:, 1] needs kp >= 2.
    const int kp = pp.width, kg = gp.width;
    if (kp < 2 || !(kp == kg || kg == 1 || kp == 1)) return 0.0;
    const int k = std::max(kp, kg);
    thread_local std::vector<double> cost;
    cost.resize(m * n);
    for (size_t i = 0; i < m; ++i) {
        const double* a = &pb.v[i * 4];
        const double* p = &pp.v[i * size_t(kp)];
        // batch_points_in_box: the predicted point in its OWN predicted box, inclusive.
        const bool inside = p[0] >= a[0] && p[0] <= a[2] && p[1] >= a[1] && p[1] <= a[3];
        for (size_t j = 0; j < n; ++j) {
            const double* b = &gb.v[j * 4];
            const double* g = &gp.v[j * size_t(kg)];
            const double xa = std::max(a[0], b[0]), ya = std::max(a[1], b[1]);
            const double xb = std::min(a[2], b[2]), yb = std::min(a[3], b[3]);
            const double inter = std::max(0.0, xb - xa + 1) * std::max(0.0, yb - ya + 1);
            const double area_a = (a[2] - a[0] + 1) * (a[3] - a[1] + 1);
            const double area_b = (b[2] - b[0] + 1) * (b[3] - b[1] + 1);
            const double iou = inter / (area_a + area_b - inter);  // IEEE: x/0 -> inf, 0/0 -> nan (numpy)
            const double l1 = (((std::fabs(a[0] - b[0]) + std::fabs(a[1] - b[1])) + std::fabs(a[2] - b[2])) +
                               std::fabs(a[3] - b[3])) / 4.0;
            double sq = 0;
            for (int c = 0; c < k; ++c) {
                const double dd = p[kp == 1 ? 0 : c] - g[kg == 1 ? 0 : c];
                sq += dd * dd;
            }
            const double dist = std::sqrt(sq);
            const double r = double(iou > cfg.iou_threshold) + double(l1 < cfg.l1_threshold) +
                             double(dist < cfg.point_threshold && inside);
            cost[i * n + j] = 3.0 - r;
        }
    }
    const double min_cost = assignment_min_cost(cost.data(), int(m), int(n));
    const double matched = double(std::min(m, n));
    return (matched * 3.0 - min_cost) / double(std::max(m, n));
}

// aff_r1_score_non_repeat_reward: split on '.', strip, drop empties; 0 at the second repeat.
// The set of seen sentences is a flat open-addressing table reused across calls (no allocation per
// sentence, as std::unordered_set would make).
double ref_non_repeat(std::string_view s) {
    thread_local std::vector<std::string_view> table;
    thread_local std::vector<uint32_t> used;  // slot indices filled in this call, to clear cheaply
    size_t sentences = 1;
    for (char c : s) sentences += c == '.';
    size_t cap = 16;
    while (cap < sentences * 2) cap <<= 1;
    if (table.size() < cap) table.assign(cap, std::string_view());
    cap = table.size();
    const size_t mask = cap - 1;
    auto hash = [](std::string_view v) {
        uint64_t h = 1469598103934665603ULL;  // FNV-1a
        for (unsigned char c : v) h = (h ^ c) * 1099511628211ULL;
        return h;
    };
    int repeats = 0;
    double result = 1.0;
    size_t pos = 0;
    while (pos <= s.size()) {
        size_t dot = s.find('.', pos);
        size_t end = dot == std::string_view::npos ? s.size() : dot;
        std::string_view sentence = detail::py_strip(s.substr(pos, end - pos));
        if (!sentence.empty()) {
            size_t slot = size_t(hash(sentence)) & mask;
            bool seen = false;
            while (table[slot].data() != nullptr) {
                if (table[slot] == sentence) { seen = true; break; }
                slot = (slot + 1) & mask;
            }
            if (seen) ++repeats;
            if (repeats >= 2) { result = 0.0; break; }
            if (!seen) {
                table[slot] = sentence;
                used.push_back(uint32_t(slot));
            }
        }
        if (dot == std::string_view::npos) break;
        pos = dot + 1;
    }
    for (uint32_t u : used) table[u] = std::string_view();
    used.clear();
    return result;
}

// aff_reward_compute_score with gensim's list semantics: exactly one item gives a real cosine; two
// or more make `sim > 0.8` ambiguous and the term 0.
double ref_affordance(const json_doc& pred, std::string_view aff_name, const reward_config& cfg,
                      const word_similarity* sim) {
    const jnode& data = pred.root();
    if (data.type != jtype::array) return 0.0;  // dict/str items cannot be indexed by 'affordance'
    const jnode* only = nullptr;
    bool ok = true;
    pred.for_each(data, [&](const jnode& item) {
        if (item.type != jtype::object) { ok = false; return; }
        const jnode* a = pred.find(item, "affordance");
        if (!a) { ok = false; return; }
        only = a;
    });
    if (!ok || data.count != 1 || !only) return 0.0;
    if (only->type != jtype::string) return 0.0;  // not reproduced: an integer indexing gensim's table
    std::optional<double> s = sim ? sim->similarity(pred.str(*only), aff_name)
                                  : exact_similarity().similarity(pred.str(*only), aff_name);
    return (s && *s > cfg.similarity_threshold) ? 1.0 : 0.0;
}

reward_breakdown score_reference(std::string_view predict, std::string_view solution, std::string_view aff_name,
                                 bool vision_reasoner, const reward_config& cfg, const word_similarity* sim) {
    reward_breakdown r;
    r.similarity = vision_reasoner ? "none" : (sim ? sim->name() : "exact");
    thread_local json_doc pred, gt;
    // A GRPO step scores a group of responses against one solution: parse it once.
    thread_local std::string gt_text;
    thread_local bool gt_ok = false, gt_valid = false;
    if (!gt_valid || solution != gt_text) {
        gt_text.assign(solution);
        gt_ok = detail::json_lite_parse(solution, gt);
        gt_valid = true;
    }
    std::string_view group;
    const bool have_group = py_answer_group(predict, group);
    const bool pred_ok = have_group && detail::json_lite_parse(group, pred);
    if (pred_ok) r.predicted_items = int(std::max<int64_t>(py_len(pred, pred.root()), -1));
    if (gt_ok) r.gt_items = int(std::max<int64_t>(py_len(gt, gt.root()), -1));

    r.think_format = py_think_fullmatch(predict, !vision_reasoner) ? 1.0 : 0.0;
    r.answer_format = pred_ok ? ref_answer_format(pred, !vision_reasoner) : 0.0;
    r.accuracy = (pred_ok && gt_ok) ? ref_accuracy(pred, gt, cfg) : 0.0;
    r.non_repeat = ref_non_repeat(predict);
    if (!vision_reasoner) {
        r.affordance = pred_ok ? ref_affordance(pred, aff_name, cfg, sim) : 0.0;
        if (pred_ok && gt_ok) {
            int64_t a = py_len(pred, pred.root()), b = py_len(gt, gt.root());
            r.box_num = (a >= 0 && b >= 0 && a == b) ? 1.0 : 0.0;
        }
    }
    // The Python sum's order: (think + seg) + accuracy + non_repeat + aff + box_num.
    double format = cfg.w_think_format * r.think_format + cfg.w_answer_format * r.answer_format;
    r.total = format + cfg.w_accuracy * r.accuracy + cfg.w_non_repeat * r.non_repeat;
    if (!vision_reasoner) r.total = r.total + cfg.w_affordance * r.affordance + cfg.w_box_num * r.box_num;
    return r;
}

// ---------------------------------------------------------------------------------------------
// Default profile: the same terms, from the tolerant parser, with the quirks fixed.

}  // namespace

std::string reward_label_normalise(std::string_view s) {
    std::string out;
    s = detail::py_strip(s);
    for (char c : s) {
        if (c == ' ' || c == '-') out.push_back('_');
        else out.push_back(char(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c));
    }
    return out;
}

namespace {

bool only_space(std::string_view s) { return detail::py_strip(s).empty(); }

reward_breakdown score_default(std::string_view predict, std::string_view solution, std::string_view aff_name,
                               const reward_config& cfg, const word_similarity* sim) {
    reward_breakdown r;
    exact_similarity exact;
    const word_similarity* s = sim ? sim : &exact;
    r.similarity = s->name();
    const response resp = response_parse(predict);
    const answer_parse gt = answer_parse_json(solution);
    if (gt.json_ok) r.gt_items = gt.is_list ? int(gt.items.size()) + gt.non_object_items : -1;
    const bool answer_ok = resp.answer.state != block_state::none && resp.parsed.json_ok && resp.parsed.is_list;
    if (!answer_ok) {
        // Fix of quirk 3: an unparseable response scores 0 on every term (the reference leaves
        // non_repeat at 1).
        if (resp.answer.state == block_state::none) r.notes.push_back("no <answer> block");
        else if (!resp.parsed.json_ok) r.notes.push_back("answer is not valid JSON: " + resp.parsed.diagnostic.message);
        else r.notes.push_back("answer is not a JSON list");
        return r;
    }
    r.predicted_items = int(resp.parsed.items.size()) + resp.parsed.non_object_items;

    // think_format (fix of quirk 4): the three blocks complete, in order, once each, with nothing but
    // whitespace around them.
    {
        const text_block &t = resp.think, &rt = resp.rethink, &a = resp.answer;
        bool ok = t.state == block_state::complete && rt.state == block_state::complete &&
                  a.state == block_state::complete && t.repeats == 0 && rt.repeats == 0 && a.repeats == 0 &&
                  t.close_end <= rt.open && rt.close_end <= a.open;
        if (ok)
            ok = only_space(predict.substr(0, t.open)) && only_space(predict.substr(t.close_end, rt.open - t.close_end)) &&
                 only_space(predict.substr(rt.close_end, a.open - rt.close_end)) && only_space(predict.substr(a.close_end));
        r.think_format = ok ? 1.0 : 0.0;
        if (!ok) r.notes.push_back("structure is not <think></think> <rethink></rethink> <answer></answer>");
    }
    // answer_format (fix of quirk 5): values checked, not just keys; non-objects score 0.
    const auto& items = resp.parsed.items;
    const int total_items = r.predicted_items;
    if (total_items > 0) {
        double sum = 0;
        for (const answer_item& it : items)
            sum += double(it.bbox_ok) + double(it.point_ok) + double(it.affordance_ok && !it.affordance.empty());
        r.answer_format = sum / double(total_items);
    }
    // accuracy (fix of quirk 5): items without a valid box and point simply stay unmatched.
    if (gt.json_ok && gt.is_list) {
        std::vector<const answer_item*> p, g;
        for (const answer_item& it : items)
            if (it.bbox_ok && it.point_ok) p.push_back(&it);
        for (const answer_item& it : gt.items)
            if (it.bbox_ok && it.point_ok) g.push_back(&it);
        const size_t cut = size_t(std::max(cfg.max_items, 0));
        size_t m = std::min(p.size(), cut), n = std::min(g.size(), cut);
        size_t denom = std::max(std::min(size_t(total_items), cut), std::min(size_t(r.gt_items), cut));
        if (m > 0 && n > 0) {
            std::vector<double> cost(m * n);
            for (size_t i = 0; i < m; ++i) {
                const box& a = p[i]->bbox;
                const point& pt = p[i]->point;
                const bool inside = pt.x >= a.x1 && pt.x <= a.x2 && pt.y >= a.y1 && pt.y <= a.y2;
                for (size_t j = 0; j < n; ++j) {
                    const box& b = g[j]->bbox;
                    const double iou = box_iou_inclusive(a, b);
                    const double l1 = (std::fabs(a.x1 - b.x1) + std::fabs(a.y1 - b.y1) + std::fabs(a.x2 - b.x2) +
                                       std::fabs(a.y2 - b.y2)) / 4.0;
                    const double dist = std::hypot(pt.x - g[j]->point.x, pt.y - g[j]->point.y);
                    cost[i * n + j] = 3.0 - (double(iou > cfg.iou_threshold) + double(l1 < cfg.l1_threshold) +
                                             double(dist < cfg.point_threshold && inside));
                }
            }
            r.accuracy = (double(std::min(m, n)) * 3.0 - assignment_min_cost(cost.data(), int(m), int(n))) / double(denom);
        }
        // box_num (fix of quirk 5): counts list items only.
        r.box_num = size_t(total_items) == size_t(r.gt_items) ? 1.0 : 0.0;
    } else {
        r.notes.push_back("the solution is not a JSON list of {bbox_2d, point_2d}");
    }
    r.non_repeat = ref_non_repeat(predict);
    // affordance (fix of quirk 1): per item, normalised labels ("Hold" -> "hold", "cut with" ->
    // "cut_with"), averaged over the items.
    if (total_items > 0) {
        const std::string gt_label = reward_label_normalise(aff_name);
        double hits = 0;
        for (const answer_item& it : items) {
            if (!it.affordance_ok) continue;
            std::optional<double> v = s->similarity(reward_label_normalise(it.affordance), gt_label);
            if (v && *v > cfg.similarity_threshold) hits += 1;
        }
        r.affordance = hits / double(total_items);
    }
    r.total = cfg.w_think_format * r.think_format + cfg.w_answer_format * r.answer_format + cfg.w_accuracy * r.accuracy +
              cfg.w_non_repeat * r.non_repeat + cfg.w_affordance * r.affordance + cfg.w_box_num * r.box_num;
    return r;
}

}  // namespace

reward_breakdown reward_score(std::string_view predict, std::string_view solution, std::string_view aff_name,
                              reward_profile profile, const reward_config& cfg, const word_similarity* sim) {
    switch (profile) {
        case reward_profile::reference: return score_reference(predict, solution, aff_name, false, cfg, sim);
        case reward_profile::vision_reasoner: return score_reference(predict, solution, aff_name, true, cfg, sim);
        case reward_profile::default_profile: return score_default(predict, solution, aff_name, cfg, sim);
    }
    return {};
}

}  // namespace aff
