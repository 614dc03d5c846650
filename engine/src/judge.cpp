// judge.cpp - see aff/judge.h.
#include "aff/judge.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "json_lite.h"

namespace aff {

using detail::jnode;
using detail::json_doc;
using detail::jtype;
using detail::jtype_name;

// ---- Overlay ---------------------------------------------------------------------------------------

namespace {

inline void put(rgb_image& im, int x, int y, rgb8 c) {
    uint8_t* p = im.pixels.data() + (size_t(y) * size_t(im.width) + size_t(x)) * 3;
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
}

void fill_rect(rgb_image& im, int x1, int y1, int x2, int y2, rgb8 c) {  // inclusive, clipped
    x1 = std::max(x1, 0), y1 = std::max(y1, 0);
    x2 = std::min(x2, im.width - 1), y2 = std::min(y2, im.height - 1);
    for (int y = y1; y <= y2; ++y)
        for (int x = x1; x <= x2; ++x) put(im, x, y, c);
}

void fill_disc(rgb_image& im, double cx, double cy, double r, rgb8 c) {
    const int x1 = int(std::floor(cx - r)), x2 = int(std::ceil(cx + r));
    const int y1 = int(std::floor(cy - r)), y2 = int(std::ceil(cy + r));
    for (int y = std::max(y1, 0); y <= std::min(y2, im.height - 1); ++y)
        for (int x = std::max(x1, 0); x <= std::min(x2, im.width - 1); ++x)
            if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) put(im, x, y, c);
}

int round_pos(double v) {
    return int(std::floor(v + 0.5));
}

}  // namespace

result<rgb_image> judge_overlay_render(const rgb_image& img, mask_view m, const std::vector<box>& boxes,
                                       const std::vector<point>& points, const overlay_style& st) {
    if (img.width <= 0 || img.height <= 0 || img.pixels.size() != size_t(img.width) * size_t(img.height) * 3)
        return make_error(errc::invalid_argument,
                          "the image to overlay is empty or its buffer is inconsistent", "image");
    if (m.width != img.width || m.height != img.height || (!m.data && m.width * m.height > 0))
        return make_error(errc::size_mismatch,
                          "the mask is " + std::to_string(m.width) + "x" + std::to_string(m.height) +
                              " but the image is " + std::to_string(img.width) + "x" +
                              std::to_string(img.height) + " (overlay masks in original pixels)",
                          "mask");
    const int w = img.width, h = img.height;
    const int short_side = std::min(w, h);
    const int cw = st.contour_width > 0 ? st.contour_width : std::max(1, round_pos(short_side / 320.0));
    const int lw = st.line_width > 0 ? st.line_width : cw;
    const double pr = st.point_radius > 0 ? st.point_radius : std::max(3, round_pos(short_side / 100.0));
    const double a = std::clamp(st.alpha, 0.0, 1.0);
    rgb_image out = img;
    // Tint.
    const double tint[3] = {double(st.tint.r), double(st.tint.g), double(st.tint.b)};
    for (int y = 0; y < h; ++y) {
        const uint8_t* mr = m.row(y);
        uint8_t* p = out.pixels.data() + size_t(y) * size_t(w) * 3;
        for (int x = 0; x < w; ++x) {
            if (!mr[x]) continue;
            for (int c = 0; c < 3; ++c)
                p[x * 3 + c] = uint8_t(std::lround((1.0 - a) * p[x * 3 + c] + a * tint[c]));
        }
    }
    // Contour: foreground pixels within `cw` 4-connected erosion steps of the background / border.
    std::vector<uint8_t> level(size_t(w) * size_t(h), 0);  // 0 background, k: contour ring k, 255 inside
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) level[size_t(y) * size_t(w) + size_t(x)] = m.row(y)[x] ? 255 : 0;
    for (int ring = 1; ring <= cw; ++ring) {
        std::vector<size_t> hits;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t i = size_t(y) * size_t(w) + size_t(x);
                if (level[i] != 255) continue;
                auto outside = [&](int xx, int yy) {
                    if (xx < 0 || yy < 0 || xx >= w || yy >= h) return true;
                    const uint8_t v = level[size_t(yy) * size_t(w) + size_t(xx)];
                    return v != 255 && v < ring;  // background or an earlier ring
                };
                if (outside(x - 1, y) || outside(x + 1, y) || outside(x, y - 1) || outside(x, y + 1))
                    hits.push_back(i);
            }
        for (size_t i : hits) level[i] = uint8_t(ring);
    }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const uint8_t v = level[size_t(y) * size_t(w) + size_t(x)];
            if (v != 0 && v != 255) put(out, x, y, st.contour);
        }
    // Boxes: outline `lw` pixels wide, drawn inward from the inclusive edges.
    for (const box& b : boxes) {
        const int x1 = round_pos(std::min(b.x1, b.x2)), x2 = round_pos(std::max(b.x1, b.x2));
        const int y1 = round_pos(std::min(b.y1, b.y2)), y2 = round_pos(std::max(b.y1, b.y2));
        const int t = lw - 1;
        fill_rect(out, x1, y1, x2, std::min(y1 + t, y2), st.box);
        fill_rect(out, x1, std::max(y2 - t, y1), x2, y2, st.box);
        fill_rect(out, x1, y1, std::min(x1 + t, x2), y2, st.box);
        fill_rect(out, std::max(x2 - t, x1), y1, x2, y2, st.box);
    }
    // Points: a white ring around a coloured disc.
    for (const point& p : points) {
        fill_disc(out, p.x, p.y, pr + std::max(1, lw), rgb8{255, 255, 255});
        fill_disc(out, p.x, p.y, pr, st.point);
    }
    return out;
}

// ---- Prompt ----------------------------------------------------------------------------------------

namespace {
constexpr std::string_view k_judge_system =
    "You check affordance segmentation results for a dataset. You look carefully at the image and answer "
    "with one JSON object only.";
}  // namespace

std::string_view judge_prompt_system() {
    return k_judge_system;
}

std::string judge_prompt_render(const judge_prompt_input& in) {
    std::string s;
    s.reserve(1024 + in.reasoning.size() + in.answer.size() + in.instruction.size());
    s += "The image shows a model's prediction drawn over the photo: the predicted region is tinted magenta "
         "with a "
         "yellow outline, the predicted boxes are green rectangles and the predicted points are red dots "
         "with a "
         "white ring.\n";
    s += "Instruction: \"";
    s += in.instruction;
    s += "\"\n";
    if (!in.object.empty()) s += "Object: " + in.object + "\n";
    if (!in.part.empty()) s += "Expected part: " + in.part + "\n";
    if (!in.affordance.empty()) s += "Affordance: " + in.affordance + "\n";
    s += "The model's reasoning:\n";
    s += in.reasoning.empty() ? std::string("(none)") : in.reasoning;
    s += "\nThe model's answer (boxes and points in image pixels):\n";
    s += in.answer.empty() ? std::string("(none)") : in.answer;
    s +=
        "\nQuestion: does the magenta region cover the part of the object that the instruction asks for, the "
        "whole part and little else? Judge the region in the image, not the reasoning. Use \"accept\" when "
        "it is "
        "the right part and tight, \"reject\" when it is the wrong part or object, or misses most of the "
        "part, and "
        "\"unsure\" when the image does not let you decide.\n";
    s += "Reply with exactly one JSON object and nothing else: {\"verdict\": \"accept\" or \"reject\" or "
         "\"unsure\", "
         "\"score\": an integer from 0 (wrong) to 10 (exactly the right part), \"reason\": \"one short "
         "sentence\"}";
    return s;
}

// ---- Verdict ---------------------------------------------------------------------------------------

const char* verdict_kind_name(verdict_kind v) {
    switch (v) {
        case verdict_kind::accept:
            return "accept";
        case verdict_kind::reject:
            return "reject";
        case verdict_kind::unsure:
            return "unsure";
    }
    return "?";
}

const char* judge_parse_mode_name(judge_parse_mode m) {
    return m == judge_parse_mode::strict ? "strict" : "lenient";
}

namespace {

bool json_ws(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

error verr(errc code, std::string msg, std::string field, int64_t column) {
    error e = make_error(code, std::move(msg), std::move(field));
    e.column = column;
    return e;
}

std::string lower_trim(std::string_view s) {
    size_t b = 0, e = s.size();
    while (b < e && json_ws(s[b])) ++b;
    while (e > b && json_ws(s[e - 1])) --e;
    std::string o(s.substr(b, e - b));
    for (char& c : o)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return o;
}

// Reads the verdict object `obj` (in doc `d`, at byte `base` of the reply).
result<judge_verdict> read_verdict(const json_doc& d, const jnode& obj, size_t base, judge_parse_mode mode) {
    const int64_t col0 = int64_t(base);
    auto col = [&](const jnode* n) { return int64_t(base + (n ? n->offset : 0)); };
    if (obj.type != jtype::object)
        return verr(errc::wrong_type,
                    std::string("the verdict is ") + jtype_name(obj.type) + ", expected a JSON object", "",
                    col0);
    judge_verdict v;
    v.mode = mode;
    v.offset = base;
    if (mode == judge_parse_mode::strict) {
        std::string unexpected;
        d.for_each(obj, [&](const jnode& m) {
            std::string_view k = d.key(m);
            if (k != "verdict" && k != "score" && k != "reason" && unexpected.empty())
                unexpected = std::string(k);
        });
        if (!unexpected.empty())
            return verr(errc::unsupported,
                        "unexpected key '" + unexpected + "' (strict: only verdict, score and reason)",
                        unexpected, col0);
    }
    const jnode* jv = d.find(obj, "verdict");
    if (!jv) return verr(errc::missing_field, "the verdict object has no 'verdict'", "verdict", col0);
    if (jv->type != jtype::string)
        return verr(errc::wrong_type,
                    std::string("'verdict' is ") + jtype_name(jv->type) + ", expected a string", "verdict",
                    col(jv));
    std::string name(d.str(*jv));
    if (mode == judge_parse_mode::lenient) {
        name = lower_trim(name);
        if (name == "accepted") name = "accept";
        if (name == "rejected") name = "reject";
        if (name == "uncertain") name = "unsure";
    }
    if (name == "accept")
        v.verdict = verdict_kind::accept;
    else if (name == "reject")
        v.verdict = verdict_kind::reject;
    else if (name == "unsure")
        v.verdict = verdict_kind::unsure;
    else
        return verr(
            errc::invalid_argument,
            "'verdict' is \"" + std::string(d.str(*jv)) + "\"; expected \"accept\", \"reject\" or \"unsure\"",
            "verdict", col(jv));
    const jnode* js = d.find(obj, "score");
    if (!js) return verr(errc::missing_field, "the verdict object has no 'score'", "score", col0);
    if (js->type == jtype::integer || js->type == jtype::number) {
        v.score = js->d;
    } else if (mode == judge_parse_mode::lenient && js->type == jtype::string) {
        std::string t = lower_trim(d.str(*js));
        if (t.size() > 3 && t.substr(t.size() - 3) == "/10") t.resize(t.size() - 3);
        char* end = nullptr;
        const double x = std::strtod(t.c_str(), &end);
        if (t.empty() || end != t.c_str() + t.size())
            return verr(errc::wrong_type,
                        "'score' is the string \"" + std::string(d.str(*js)) + "\", not a number", "score",
                        col(js));
        v.score = x;
    } else {
        return verr(errc::wrong_type,
                    std::string("'score' is ") + jtype_name(js->type) + ", expected a number 0-10", "score",
                    col(js));
    }
    if (!std::isfinite(v.score) || v.score < 0 || v.score > 10) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%g", v.score);
        return verr(errc::invalid_argument, std::string("'score' is ") + buf + ", outside 0..10", "score",
                    col(js));
    }
    const jnode* jr = d.find(obj, "reason");
    if (!jr) {
        if (mode == judge_parse_mode::strict)
            return verr(errc::missing_field, "the verdict object has no 'reason'", "reason", col0);
    } else if (jr->type == jtype::string) {
        v.reason = std::string(d.str(*jr));
    } else if (mode == judge_parse_mode::strict) {
        return verr(errc::wrong_type,
                    std::string("'reason' is ") + jtype_name(jr->type) + ", expected a string", "reason",
                    col(jr));
    } else if (jr->type != jtype::null) {
        v.reason = detail::json_lite_dump(d, *jr);
    }
    return v;
}

constexpr detail::json_options k_verdict_json{false, 64, 4300};

// End (one past '}') of the balanced object starting at `open`, strings respected; npos if unbalanced.
size_t balanced_end(std::string_view s, size_t open) {
    int depth = 0;
    bool in_str = false, esc = false;
    for (size_t i = open; i < s.size(); ++i) {
        const char c = s[i];
        if (in_str) {
            if (esc)
                esc = false;
            else if (c == '\\')
                esc = true;
            else if (c == '"')
                in_str = false;
            continue;
        }
        if (c == '"')
            in_str = true;
        else if (c == '{' || c == '[')
            ++depth;
        else if (c == '}' || c == ']') {
            if (--depth == 0) return c == '}' ? i + 1 : std::string_view::npos;
        }
    }
    return std::string_view::npos;
}

result<judge_verdict> parse_strict(std::string_view reply) {
    json_doc d;
    if (!detail::json_lite_parse(reply, d, k_verdict_json)) {
        size_t first = 0;
        while (first < reply.size() && json_ws(reply[first])) ++first;
        std::string hint;
        if (first < reply.size() && reply[first] != '{')
            hint =
                " (strict mode wants the JSON object alone; use the lenient mode for fenced or wrapped "
                "replies)";
        return verr(errc::parse_error, "the judge reply is not one JSON object: " + d.error_message + hint,
                    "", int64_t(d.error_offset));
    }
    return read_verdict(d, d.root(), 0, judge_parse_mode::strict);
}

result<judge_verdict> parse_lenient(std::string_view reply) {
    // Search region: inside the first ``` fence when there is one, else the whole reply.
    size_t lo = 0, hi = reply.size();
    const size_t fence = reply.find("```");
    if (fence != std::string_view::npos) {
        size_t body = reply.find('\n', fence);
        const size_t close =
            body == std::string_view::npos ? std::string_view::npos : reply.find("```", body);
        if (body != std::string_view::npos && close != std::string_view::npos) {
            lo = body + 1;
            hi = close;
        }
    }
    error last = verr(errc::parse_error, "no JSON object found in the judge reply", "", 0);
    bool found_any = false;
    for (int pass = 0; pass < 2; ++pass) {
        const size_t a = pass == 0 ? lo : 0, b = pass == 0 ? hi : reply.size();
        if (pass == 1 && lo == 0 && hi == reply.size()) break;
        for (size_t open = reply.find('{', a); open != std::string_view::npos && open < b;
             open = reply.find('{', open + 1)) {
            const size_t end = balanced_end(reply.substr(0, b), open);
            if (end == std::string_view::npos) continue;
            json_doc d;
            if (!detail::json_lite_parse(reply.substr(open, end - open), d, k_verdict_json)) {
                if (!found_any)
                    last = verr(errc::parse_error,
                                "malformed JSON object in the judge reply: " + d.error_message, "",
                                int64_t(open + d.error_offset));
                found_any = true;
                continue;
            }
            if (!d.find(d.root(), "verdict")) continue;  // some other object in the prose
            auto v = read_verdict(d, d.root(), open, judge_parse_mode::lenient);
            if (v) {
                size_t first = 0;
                while (first < reply.size() && json_ws(reply[first])) ++first;
                size_t last_nonws = reply.size();
                while (last_nonws > 0 && json_ws(reply[last_nonws - 1])) --last_nonws;
                v->extracted = !(open == first && end == last_nonws);
            }
            return v;
        }
    }
    return last;
}

}  // namespace

result<judge_verdict> judge_verdict_parse(std::string_view reply, judge_parse_mode mode) {
    return mode == judge_parse_mode::strict ? parse_strict(reply) : parse_lenient(reply);
}

result<judge_verdict> judge_verdict_parse_any(std::string_view reply) {
    auto s = parse_strict(reply);
    if (s) return s;
    return parse_lenient(reply);
}

namespace {
std::string score_text(double v) {
    char buf[32];
    if (v == std::floor(v))
        std::snprintf(buf, sizeof buf, "%.0f", v);
    else
        std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}
}  // namespace

std::string judge_verdict_json(const judge_verdict& v) {
    std::string s = "{\"verdict\":\"";
    s += verdict_kind_name(v.verdict);
    s += "\",\"score\":";
    s += score_text(v.score);
    s += ",\"reason\":";
    detail::json_lite_append_string(s, v.reason);
    s += '}';
    return s;
}

// ---- Policy ----------------------------------------------------------------------------------------

const char* judge_decision_name(judge_decision d) {
    switch (d) {
        case judge_decision::accept:
            return "accept";
        case judge_decision::reject:
            return "reject";
        case judge_decision::human:
            return "human";
    }
    return "?";
}

status judge_policy_check(const judge_policy& p) {
    if (!std::isfinite(p.accept_min_score) || !std::isfinite(p.reject_max_score) || p.reject_max_score < 0 ||
        p.accept_min_score > 10 || !(p.reject_max_score < p.accept_min_score))
        return make_error(
            errc::invalid_argument,
            "judge policy thresholds must satisfy 0 <= reject_max_score < accept_min_score <= 10, got "
            "reject <= " +
                score_text(p.reject_max_score) + ", accept >= " + score_text(p.accept_min_score),
            "policy");
    return ok();
}

judge_decision judge_policy_apply(const judge_policy& p, const judge_verdict& v) {
    if (v.verdict == verdict_kind::accept && v.score >= p.accept_min_score) return judge_decision::accept;
    if (v.verdict == verdict_kind::reject || v.score <= p.reject_max_score) return judge_decision::reject;
    return judge_decision::human;
}

std::string judge_policy_describe(const judge_policy& p) {
    return std::string(judge_policy_key) + " accept>=" + score_text(p.accept_min_score) +
           " reject<=" + score_text(p.reject_max_score);
}

// ---- Geometric judge -------------------------------------------------------------------------------

namespace {
std::string fmt(const char* f, double a, double b = 0, double c = 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, f, a, b, c);
    return buf;
}
}  // namespace

geometric_judgement judge_geometric(const geometric_judge_input& in, const geometric_judge_config& cfg) {
    geometric_judgement g;
    const mask_view& m = in.mask;
    const bool has_image = m.width > 0 && m.height > 0 && m.data;
    const int64_t area = has_image ? mask_area(m) : 0;
    const double image_area = has_image ? double(m.width) * double(m.height) : 0.0;
    box mb;
    const bool nonempty = area > 0 && mask_bbox(m, mb);

    judge_check pts;
    pts.name = "points_inside";
    pts.applicable = !in.points.empty();
    if (pts.applicable) {
        int inside = 0;
        for (const point& p : in.points) {
            const int x = round_pos(p.x), y = round_pos(p.y);
            if (has_image && x >= 0 && y >= 0 && x < m.width && y < m.height && m.at(x, y)) ++inside;
        }
        pts.value = double(inside) / double(in.points.size());
        pts.passed = pts.value >= cfg.min_points_inside;
        pts.detail = std::to_string(inside) + "/" + std::to_string(in.points.size()) + " points on the mask";
        if (!pts.passed) pts.detail += fmt(" (%.2f < %.2f)", pts.value, cfg.min_points_inside);
    } else {
        pts.detail = "no answer points";
    }

    judge_check biou, inbox;
    biou.name = "box_iou";
    inbox.name = "mask_in_boxes";
    biou.applicable = inbox.applicable = !in.boxes.empty();
    if (biou.applicable) {
        box hull{1e300, 1e300, -1e300, -1e300};
        for (const box& b : in.boxes) {
            hull.x1 = std::min({hull.x1, b.x1, b.x2});
            hull.y1 = std::min({hull.y1, b.y1, b.y2});
            hull.x2 = std::max({hull.x2, b.x1, b.x2});
            hull.y2 = std::max({hull.y2, b.y1, b.y2});
        }
        biou.value = nonempty ? box_iou_inclusive(mb, hull) : 0.0;
        biou.passed = biou.value >= cfg.min_box_iou;
        biou.detail = nonempty ? fmt("IoU %.3f of the mask's box with the answer boxes' hull", biou.value)
                               : std::string("the mask is empty");
        if (nonempty && !biou.passed) biou.detail += fmt(" (< %.2f)", cfg.min_box_iou);
        int64_t in_any = 0;
        if (nonempty) {
            for (int y = int(mb.y1); y <= int(mb.y2); ++y) {
                const uint8_t* row = m.row(y);
                for (int x = int(mb.x1); x <= int(mb.x2); ++x) {
                    if (!row[x]) continue;
                    for (const box& b : in.boxes) {
                        if (x >= std::min(b.x1, b.x2) && x <= std::max(b.x1, b.x2) &&
                            y >= std::min(b.y1, b.y2) && y <= std::max(b.y1, b.y2)) {
                            ++in_any;
                            break;
                        }
                    }
                }
            }
        }
        inbox.value = nonempty ? double(in_any) / double(area) : 0.0;
        inbox.passed = inbox.value >= cfg.min_mask_in_boxes;
        inbox.detail = nonempty ? fmt("%.1f%% of the mask inside the answer boxes", 100.0 * inbox.value)
                                : std::string("the mask is empty");
        if (nonempty && !inbox.passed) inbox.detail += fmt(" (< %.1f%%)", 100.0 * cfg.min_mask_in_boxes);
    } else {
        biou.detail = inbox.detail = "no answer boxes";
    }

    judge_check ar;
    ar.name = "area";
    ar.applicable = true;
    ar.value = image_area > 0 ? double(area) / image_area : 0.0;
    ar.passed = has_image && ar.value >= cfg.min_area_fraction && ar.value <= cfg.max_area_fraction;
    if (!has_image)
        ar.detail = "no mask";
    else if (area == 0)
        ar.detail = "the mask is empty";
    else
        ar.detail = fmt("mask covers %.3f%% of the image", 100.0 * ar.value);
    if (has_image && area > 0 && !ar.passed)
        ar.detail += ar.value < cfg.min_area_fraction ? fmt(" (< %.3f%%)", 100.0 * cfg.min_area_fraction)
                                                      : fmt(" (> %.3f%%)", 100.0 * cfg.max_area_fraction);

    judge_check rw;
    rw.name = "reward";
    rw.applicable = in.reward_total.has_value();
    if (rw.applicable) {
        const double mx = in.reward_max > 0 ? in.reward_max : 10.0;
        rw.value = *in.reward_total / mx;
        rw.passed = std::isfinite(rw.value) && rw.value >= cfg.min_reward_fraction;
        rw.detail = fmt("reward %.3g of %.3g", *in.reward_total, mx);
        if (!rw.passed) rw.detail += fmt(" (< %.0f%%)", 100.0 * cfg.min_reward_fraction);
    } else {
        rw.detail = "no reward given";
    }

    g.checks = {pts, biou, inbox, ar, rw};
    int applicable = 0, passed = 0;
    std::string failed;
    for (const judge_check& c : g.checks) {
        if (!c.applicable) continue;
        ++applicable;
        if (c.passed) {
            ++passed;
        } else {
            if (!failed.empty()) failed += "; ";
            failed += c.name + " (" + c.detail + ")";
        }
    }
    const int fails = applicable - passed;
    judge_verdict& v = g.verdict;
    v.mode = judge_parse_mode::strict;
    v.score = applicable > 0 ? std::round(100.0 * passed / applicable) / 10.0 : 0.0;
    const std::string who = std::string("geometric judge (") + judge_geometric_key + "): ";
    if (!nonempty) {
        v.verdict = verdict_kind::reject;
        v.score = 0;
        v.reason = who + "the mask is empty" + (failed.empty() ? "" : "; failed: " + failed);
    } else if (applicable == 0) {
        v.verdict = verdict_kind::reject;
        v.reason = who + "no check could be made";
    } else if (fails == 0) {
        v.verdict = verdict_kind::accept;
        v.reason = who + "all " + std::to_string(applicable) + " checks passed";
    } else {
        v.verdict = fails >= 2 ? verdict_kind::reject : verdict_kind::unsure;
        v.reason =
            who + std::to_string(fails) + " of " + std::to_string(applicable) + " checks failed: " + failed;
    }
    return g;
}

}  // namespace aff
