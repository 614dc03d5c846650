// review.cpp - see aff/review.h and docs/formats.md "Review decisions journal, version 1".
#include "aff/review.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>

#include "json_util.h"

namespace aff {

using detail::get_id;
using detail::get_string;
using detail::index_path;
using detail::join_path;
using detail::json;
using detail::ojson;
using detail::type_name;

const char* verdict_name(verdict v) {
    switch (v) {
        case verdict::accept:
            return "accept";
        case verdict::reject:
            return "reject";
        case verdict::needs_fix:
            return "needs_fix";
        case verdict::none:
            break;
    }
    return "none";
}

std::optional<verdict> verdict_parse(std::string_view s) {
    if (s == "none") return verdict::none;
    if (s == "accept") return verdict::accept;
    if (s == "reject") return verdict::reject;
    if (s == "needs_fix") return verdict::needs_fix;
    return std::nullopt;
}

const char* review_status_name(review_status s) {
    switch (s) {
        case review_status::accepted:
            return "accepted";
        case review_status::rejected:
            return "rejected";
        case review_status::needs_fix:
            return "needs_fix";
        case review_status::fixed:
            return "fixed";
        case review_status::partial:
            return "partial";
        case review_status::undecided:
            break;
    }
    return "undecided";
}

// ---- one journal line -----------------------------------------------------------------------------

namespace {

constexpr const char* known_keys[] = {"v",    "seq",         "id",   "item",    "verdict", "note",
                                      "mask", "mask_source", "user", "time_ms", "client"};

bool is_known(const std::string& k) {
    for (const char* n : known_keys)
        if (k == n) return true;
    return false;
}

// An integer field (int64). Floats with an integral value are accepted (a JS client may send 3.0).
status get_i64(const json& obj, const char* key, int64_t& out, int64_t lo, int64_t hi) {
    auto it = obj.find(key);
    if (it == obj.end() || it->is_null()) return ok();
    int64_t v = 0;
    if (it->is_number_integer()) {
        if (it->is_number_unsigned() && it->get<uint64_t>() > uint64_t(INT64_MAX))
            return make_error(errc::wrong_type, "integer out of range", key);
        v = it->get<int64_t>();
    } else if (it->is_number_float()) {
        const double d = it->get<double>();
        if (!(d == std::floor(d)) || !(std::fabs(d) < 9e15))
            return make_error(errc::wrong_type, "must be an integer, found " + it->dump(), key);
        v = int64_t(d);
    } else {
        return make_error(errc::wrong_type, std::string("must be an integer, found ") + type_name(*it), key);
    }
    if (v < lo || v > hi)
        return make_error(errc::wrong_type,
                          "integer out of range: " + std::to_string(v) + " (allowed " + std::to_string(lo) +
                              ".." + std::to_string(hi) + ")",
                          key);
    out = v;
    return ok();
}

result<rle> mask_from_json(const json& v, const std::string& path) {
    if (!v.is_object())
        return make_error(
            errc::wrong_type,
            std::string("a mask must be a COCO RLE object {\"size\": [H, W], \"counts\": ...}, found ") +
                type_name(v),
            path);
    auto sz = v.find("size");
    if (sz == v.end())
        return make_error(errc::missing_field, "COCO RLE without 'size' [H, W]", join_path(path, "size"));
    double hw[2];
    if (status s = detail::number_array(*sz, 2, join_path(path, "size"), hw); !s) return s.error();
    for (double d : hw)
        if (d < 0 || d != std::floor(d) || d > double(1 << 30))
            return make_error(errc::wrong_type, "size must be two non-negative integers [H, W]",
                              join_path(path, "size"));
    const int h = int(hw[0]), w = int(hw[1]);
    auto c = v.find("counts");
    if (c == v.end())
        return make_error(errc::missing_field, "COCO RLE without 'counts'", join_path(path, "counts"));
    if (c->is_string()) {
        result<rle> r = rle_from_string(c->get_ref<const std::string&>(), h, w);
        if (!r) r.error().field = join_path(path, "counts");
        return r;
    }
    if (c->is_array()) {
        std::vector<int64_t> counts;
        counts.reserve(c->size());
        for (size_t i = 0; i < c->size(); ++i) {
            const json& e = (*c)[i];
            if (!e.is_number_integer())
                return make_error(errc::wrong_type,
                                  std::string("uncompressed counts must be integers, found ") + type_name(e),
                                  index_path(join_path(path, "counts"), i));
            counts.push_back(e.is_number_unsigned() && e.get<uint64_t>() > uint64_t(INT64_MAX)
                                 ? INT64_MAX
                                 : e.get<int64_t>());
        }
        result<rle> r = rle_from_counts(counts, h, w);
        if (!r) r.error().field = join_path(path, "counts");
        return r;
    }
    return make_error(errc::wrong_type,
                      std::string("counts must be a string or a list of integers, found ") + type_name(*c),
                      join_path(path, "counts"));
}

// Every error of a line's field parse: the column of the field's key is not known to nlohmann's DOM,
// so field errors carry the field path and column -1; syntax errors carry the byte column.
#define AFF_REVIEW_TRY(expr)                \
    do {                                    \
        status aff_s_ = (expr);             \
        if (!aff_s_) return aff_s_.error(); \
    } while (0)

}  // namespace

result<decision> decision_parse(std::string_view line) {
    json j;
    AFF_REVIEW_TRY(detail::json_parse(line, j));
    if (!j.is_object())
        return make_error(errc::wrong_type,
                          std::string("a decision line must be a JSON object, found ") + type_name(j));
    decision d;
    int64_t version = review_format_version;
    AFF_REVIEW_TRY(get_i64(j, "v", version, 1, INT32_MAX));
    if (version > review_format_version)
        return make_error(errc::unsupported,
                          "decision written by journal version " + std::to_string(version) +
                              "; this build reads version " + std::to_string(review_format_version) +
                              ": update affordance",
                          "v");
    AFF_REVIEW_TRY(get_i64(j, "seq", d.seq, 0, INT64_MAX));
    AFF_REVIEW_TRY(get_id(j, "id", "id", d.id));
    int64_t item = -1;
    AFF_REVIEW_TRY(get_i64(j, "item", item, -1, 1 << 30));
    d.item = int(item);
    std::string v;
    AFF_REVIEW_TRY(get_string(j, "verdict", "verdict", v, true));
    std::optional<verdict> pv = verdict_parse(v);
    if (!pv)
        return make_error(errc::wrong_type,
                          "unknown verdict '" + v + "': use accept, reject, needs_fix or none", "verdict");
    d.v = *pv;
    AFF_REVIEW_TRY(get_string(j, "note", "note", d.note, false));
    if (auto m = j.find("mask"); m != j.end() && !m->is_null()) {
        result<rle> r = mask_from_json(*m, "mask");
        if (!r) return r.error();
        d.mask = std::move(r.value());
    }
    AFF_REVIEW_TRY(get_string(j, "mask_source", "mask_source", d.mask_source, false));
    AFF_REVIEW_TRY(get_string(j, "user", "user", d.user, false));
    AFF_REVIEW_TRY(get_i64(j, "time_ms", d.time_ms, INT64_MIN, INT64_MAX));
    AFF_REVIEW_TRY(get_string(j, "client", "client", d.client, false));
    json extra = json::object();
    for (auto it = j.begin(); it != j.end(); ++it)
        if (!is_known(it.key())) extra[it.key()] = it.value();
    if (!extra.empty()) d.extra_json = extra.dump(-1, ' ', false, json::error_handler_t::replace);
    return d;
}

std::string decision_to_json(const decision& d) {
    ojson j;
    j["v"] = review_format_version;
    j["seq"] = d.seq;
    j["id"] = d.id;
    j["item"] = d.item;
    j["verdict"] = verdict_name(d.v);
    j["note"] = d.note;
    if (d.mask) {
        ojson m;
        m["size"] = {d.mask->height, d.mask->width};
        m["counts"] = rle_to_string(*d.mask);
        j["mask"] = std::move(m);
    }
    j["mask_source"] = d.mask_source;
    j["user"] = d.user;
    j["time_ms"] = d.time_ms;
    j["client"] = d.client;
    if (!d.extra_json.empty()) {
        json e = json::parse(d.extra_json, nullptr, /*allow_exceptions=*/false);
        if (e.is_object())
            for (auto it = e.begin(); it != e.end(); ++it)
                if (!is_known(it.key())) j[it.key()] = it.value();
    }
    return j.dump(-1, ' ', false, ojson::error_handler_t::replace);
}

decision decision_restoring(std::string_view id, int item, const target_state& t) {
    decision d;
    d.id = std::string(id);
    d.item = item;
    d.v = t.v;
    d.note = t.note;
    d.mask = t.mask;
    d.mask_source = t.mask_source;
    return d;
}

// ---- replay ---------------------------------------------------------------------------------------

namespace {

// The verdict counts over a sample's items, as status() and curate() read them.
struct item_walk {
    int decided = 0, undecided = 0, accepts = 0, rejects = 0, fixes = 0, pending = 0;
};

void count_item(item_walk& w, verdict own, bool has_mask, verdict sample_v) {
    const verdict v = own != verdict::none ? own : sample_v;
    switch (v) {
        case verdict::none:
            ++w.undecided;
            return;
        case verdict::accept:
            ++w.decided;
            ++w.accepts;
            if (has_mask && own != verdict::none) ++w.fixes;
            return;
        case verdict::needs_fix:
            ++w.decided;
            if (has_mask && own != verdict::none)
                ++w.fixes;
            else
                ++w.pending;
            return;
        case verdict::reject:
            ++w.decided;
            ++w.rejects;
            return;
    }
}

item_walk walk_items(const sample_review& r, int n) {
    item_walk w;
    const verdict sv = r.sample.v;
    if (n >= 0) {
        auto it = r.items.begin();
        for (int k = 0; k < n; ++k) {
            while (it != r.items.end() && it->first < k) ++it;
            if (it != r.items.end() && it->first == k)
                count_item(w, it->second.v, bool(it->second.mask), sv);
            else
                count_item(w, verdict::none, false, sv);
        }
    } else {
        for (const auto& [k, t] : r.items)
            if (k >= 0) count_item(w, t.v, bool(t.mask), sv);
    }
    return w;
}

bool sample_fixed(const target_state& s) {
    return s.mask && (s.v == verdict::accept || s.v == verdict::needs_fix);
}

}  // namespace

review_status sample_review::status(int n) const {
    const target_state& s = sample;
    if (s.v == verdict::reject) return review_status::rejected;
    if (sample_fixed(s)) return review_status::fixed;
    const item_walk w = walk_items(*this, n);
    // Items the map does not list inherit the sample's verdict; with n unknown there may be some.
    const bool unknown_rest = n < 0;
    if (w.pending > 0) return review_status::needs_fix;
    if (s.v == verdict::needs_fix && (n == 0 || unknown_rest)) return review_status::needs_fix;
    if (s.v == verdict::none) {
        if (w.decided == 0) return review_status::undecided;
        if (w.undecided > 0 || unknown_rest) return review_status::partial;
    }
    if (w.fixes > 0) return review_status::fixed;
    if (w.accepts > 0 || (s.v == verdict::accept && (n == 0 || unknown_rest))) return review_status::accepted;
    return w.rejects > 0 ? review_status::rejected : review_status::undecided;
}

void review_state::apply(const decision& d) {
    sample_review& r = by_id_[d.id];
    last_seq_ = std::max(last_seq_, d.seq);
    if (d.item >= 0 && d.v == verdict::none && d.note.empty() && !d.mask) {
        r.items.erase(d.item);  // cleared: the item is undecided again
        return;
    }
    target_state& t = d.item < 0 ? r.sample : r.items[d.item];
    t.v = d.v;
    t.note = d.note;
    t.mask = d.mask;
    t.mask_source = d.mask_source;
    t.user = d.user;
    t.seq = d.seq;
    t.time_ms = d.time_ms;
}

const sample_review* review_state::find(std::string_view id) const {
    // One reused key: no allocation per lookup once it has grown (libc++ 13 has no heterogeneous find).
    thread_local std::string key;
    key.assign(id.data(), id.size());
    auto it = by_id_.find(key);
    return it == by_id_.end() ? nullptr : &it->second;
}

review_status review_state::status(std::string_view id, int items) const {
    const sample_review* r = find(id);
    return r ? r->status(items) : review_status::undecided;
}

target_state review_state::target(std::string_view id, int item) const {
    const sample_review* r = find(id);
    if (!r) return {};
    if (item < 0) return r->sample;
    auto it = r->items.find(item);
    return it == r->items.end() ? target_state{} : it->second;
}

size_t review_state::decided_count() const {
    size_t n = 0;
    for (const auto& [id, r] : by_id_) n += r.status() != review_status::undecided;
    return n;
}

review_state journal_replay(std::string_view text, replay_report* report) {
    review_state st;
    replay_report rep;
    size_t pos = 0;
    int64_t line_no = 0;
    while (pos < text.size()) {
        const size_t nl = text.find('\n', pos);
        const bool complete = nl != std::string_view::npos;
        const size_t end = complete ? nl : text.size();
        std::string_view line = text.substr(pos, end - pos);
        ++line_no;
        const size_t next = complete ? nl + 1 : text.size();
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        bool blank = true;
        for (char c : line) blank = blank && (c == ' ' || c == '\t');
        if (!blank) {
            ++rep.lines;
            result<decision> d = decision_parse(line);
            if (d) {
                st.apply(d.value());
                ++rep.applied;
            } else if (!complete) {
                rep.torn_tail = true;  // a writer killed mid-line: ignored, the next append starts afresh
            } else {
                error e = d.error();
                e.line = line_no;
                rep.problems.push_back(std::move(e));
            }
        }
        if (complete) rep.valid_bytes = next;
        pos = next;
    }
    // A last line without its newline that parsed is applied, but valid_bytes still ends at the last
    // newline: a writer truncates a torn tail to valid_bytes, or adds the missing newline, before appending.
    if (report) *report = std::move(rep);
    return st;
}

// ---- the sample list ------------------------------------------------------------------------------

namespace {

struct fold_table {
    unsigned char t[256];
    fold_table() {
        for (int i = 0; i < 256; ++i)
            t[i] = (i >= 'A' && i <= 'Z') ? (unsigned char)(i + 32) : (unsigned char)i;
    }
};
const fold_table& fold() {
    static const fold_table f;
    return f;
}

// `needle` is already folded (ASCII lower case) and not empty. Candidates for its first byte are found
// with memchr (both cases of a letter), the rest compared through the fold table.
bool contains_folded(const std::string& hay, const std::string& needle, const unsigned char* t) {
    const size_t n = hay.size(), m = needle.size();
    if (m > n) return false;
    const unsigned char* h = reinterpret_cast<const unsigned char*>(hay.data());
    const unsigned char* q = reinterpret_cast<const unsigned char*>(needle.data());
    const unsigned char lo = q[0];
    const unsigned char up = (lo >= 'a' && lo <= 'z') ? (unsigned char)(lo - 32) : lo;
    const size_t last = n - m;  // the last start position
    auto next = [&](unsigned char c, size_t from) -> size_t {
        const void* p = std::memchr(h + from, c, last + 1 - from);
        return p ? size_t(static_cast<const unsigned char*>(p) - h) : n;
    };
    size_t a = next(lo, 0), b = up != lo ? next(up, 0) : n;
    while (true) {
        const size_t i = std::min(a, b);
        if (i > last) return false;
        size_t k = 1;
        while (k < m && t[h[i + k]] == q[k]) ++k;
        if (k == m) return true;
        if (i == a) a = i + 1 <= last ? next(lo, i + 1) : n;
        if (i == b) b = i + 1 <= last ? next(up, i + 1) : n;
    }
}

bool known(double v) {
    return v >= 0;
}  // false for NaN too

}  // namespace

std::vector<review_status> list_statuses(const std::vector<sample_row>& rows, const review_state& state) {
    std::vector<review_status> st(rows.size(), review_status::undecided);
    const auto& all = state.all();
    if (all.empty()) return st;
    for (size_t i = 0; i < rows.size(); ++i) {
        auto it = all.find(rows[i].id);
        if (it != all.end()) st[i] = it->second.status(rows[i].items);
    }
    return st;
}

std::vector<int> list_select(const std::vector<sample_row>& rows, const review_state& state,
                             const list_filter& f) {
    const bool need_status = f.statuses != 0 || f.key == sort_key::status;
    return list_select(rows, need_status ? list_statuses(rows, state) : std::vector<review_status>(), f);
}

std::vector<int> list_select(const std::vector<sample_row>& rows, const std::vector<review_status>& st,
                             const list_filter& f) {
    const bool need_status = f.statuses != 0 || f.key == sort_key::status;
    assert(!need_status || st.size() == rows.size());
    std::vector<int> out;
    out.reserve(rows.size());
    std::string needle;
    const unsigned char* t = fold().t;
    for (char c : f.text) needle.push_back(char(t[(unsigned char)c]));
    for (size_t i = 0; i < rows.size(); ++i) {
        const sample_row& r = rows[i];
        if (f.statuses != 0 && !(f.statuses & (1u << unsigned(st[i])))) continue;
        if (f.iou_set && !(known(r.iou) && r.iou >= f.iou_min && r.iou <= f.iou_max)) continue;
        if (!f.object.empty() && r.object != f.object) continue;
        if (!f.affordance.empty() && r.affordance != f.affordance) continue;
        if (!f.judge.empty() && r.judge != f.judge) continue;
        if (!needle.empty() && !contains_folded(r.id, needle, t) &&
            !contains_folded(r.instruction, needle, t) && !contains_folded(r.object, needle, t) &&
            !contains_folded(r.part, needle, t) && !contains_folded(r.affordance, needle, t))
            continue;
        out.push_back(int(i));
    }
    const bool desc = f.descending;
    // Sorting on extracted keys (one allocation) with the index as the last key: a plain sort that is
    // stable, and no chasing of rows in the comparisons.
    auto by_number = [&](double sample_row::*field) {
        std::vector<std::pair<double, int>> keys(out.size());
        for (size_t k = 0; k < out.size(); ++k) {
            const double v = rows[size_t(out[k])].*field;
            // unknown last either way: +inf ascending, -inf descending (before negation)
            const double key = known(v) ? (desc ? -v : v) : HUGE_VAL;
            keys[k] = {key, out[k]};
        }
        std::sort(keys.begin(), keys.end());
        for (size_t k = 0; k < out.size(); ++k) out[k] = keys[k].second;
    };
    auto by_string = [&](const std::string sample_row::*field) {
        std::vector<std::pair<std::string_view, int>> keys(out.size());
        for (size_t k = 0; k < out.size(); ++k)
            keys[k] = {std::string_view(rows[size_t(out[k])].*field), out[k]};
        std::sort(keys.begin(), keys.end(), [desc](const auto& a, const auto& b) {
            const int c = a.first.compare(b.first);
            if (c != 0) return desc ? c > 0 : c < 0;
            return a.second < b.second;
        });
        for (size_t k = 0; k < out.size(); ++k) out[k] = keys[k].second;
    };
    switch (f.key) {
        case sort_key::dataset_order:
            if (desc) std::reverse(out.begin(), out.end());
            break;
        case sort_key::id:
            by_string(&sample_row::id);
            break;
        case sort_key::object:
            by_string(&sample_row::object);
            break;
        case sort_key::affordance:
            by_string(&sample_row::affordance);
            break;
        case sort_key::iou:
            by_number(&sample_row::iou);
            break;
        case sort_key::reward:
            by_number(&sample_row::reward);
            break;
        case sort_key::status:
            std::stable_sort(out.begin(), out.end(), [&](int a, int b) {
                return desc ? st[size_t(a)] > st[size_t(b)] : st[size_t(a)] < st[size_t(b)];
            });
            break;
    }
    return out;
}

// ---- the curated selection ------------------------------------------------------------------------

curated curate(const sample_review* r, const std::vector<rle>& item_masks,
               const std::vector<rle>& union_masks) {
    curated c;
    const int n = int(item_masks.size());
    if (!r) {
        c.reason = "undecided";
        return c;
    }
    c.status = r->status(n);
    const target_state& s = r->sample;
    auto finish = [&c]() {
        bool any = false;
        for (const rle& m : c.masks) any = any || rle_area(m) > 0;
        if (!any) {
            c.masks.clear();
            c.items.clear();
            c.fixed = false;
            c.reason = "no_mask";
            return;
        }
        c.keep = true;
        c.reason.clear();
    };
    if (s.v == verdict::reject) {
        c.reason = "rejected";
        return c;
    }
    if (sample_fixed(s)) {
        c.masks.push_back(*s.mask);
        c.items.push_back(-1);
        c.fixed = true;
        finish();
        return c;
    }
    const item_walk w = walk_items(*r, n);
    if (w.pending > 0 || (s.v == verdict::needs_fix && n == 0)) {
        c.reason = "needs_fix";
        return c;
    }
    if (w.decided == 0 && s.v == verdict::none) {
        c.reason = "undecided";
        return c;
    }
    if (w.undecided > 0) {
        c.reason = "partial";
        return c;
    }
    if (n == 0) {  // s.v == accept: the union as it is
        c.masks = union_masks;
        c.items.push_back(-1);
        finish();
        return c;
    }
    for (int k = 0; k < n; ++k) {
        auto it = r->items.find(k);
        const target_state* t = it == r->items.end() ? nullptr : &it->second;
        const verdict own = t ? t->v : verdict::none;
        const verdict v = own != verdict::none ? own : s.v;
        const bool own_mask = t && own != verdict::none && t->mask;
        if (v == verdict::accept || (v == verdict::needs_fix && own_mask)) {
            c.masks.push_back(own_mask ? *t->mask : item_masks[size_t(k)]);
            c.items.push_back(k);
            c.fixed = c.fixed || own_mask;
        }
    }
    if (c.masks.empty()) {
        c.reason = w.rejects == n ? "rejected" : "no_mask";
        return c;
    }
    finish();
    return c;
}

}  // namespace aff
