// grabcut_crop.cpp - see grabcut_crop.h: the studio's request and result around the GrabCut steps that
// shared/grabcut/grabcut_region.cpp (aff_grabcut) implements for both hosts.
#include "grabcut_crop.h"

#include <algorithm>
#include <cmath>

namespace aff::web {

grabcut_plan grabcut_plan_make(const studio::grabcut_request& req) {
    grabcut_plan p;
    const int W = req.width, H = req.height;
    if (W <= 0 || H <= 0) {
        p.error = "the image size is unknown (" + std::to_string(W) + "x" + std::to_string(H) + ")";
        return p;
    }
    if (req.labels.size() * 2 != req.points.size()) {
        p.error = std::to_string(req.points.size()) + " point coordinates for " + std::to_string(req.labels.size()) +
                  " labels (expected 2 per label)";
        return p;
    }
    std::vector<point> pts;
    std::vector<int> labels;
    for (size_t i = 0; i < req.labels.size(); ++i) {
        pts.push_back({req.points[2 * i], req.points[2 * i + 1]});
        labels.push_back(req.labels[i] == 1 ? 1 : 0);
    }
    std::optional<box> b;
    if (req.has_box)  // a drag may go either way: normalise the corners
        b = box{std::min(req.box[0], req.box[2]), std::min(req.box[1], req.box[3]), std::max(req.box[0], req.box[2]),
                std::max(req.box[1], req.box[3])};
    result<aff::grabcut_plan> r = aff::grabcut_plan_make(W, H, pts, labels, b, aff::grabcut_options{});
    if (!r) {
        p.error = r.error().message;
        return p;
    }
    static_cast<aff::grabcut_plan&>(p) = std::move(*r);
    return p;
}

studio::grabcut_result grabcut_box_result(const grabcut_plan& p) {
    studio::grabcut_result r;
    r.x0 = p.bx1;
    r.y0 = p.by1;
    r.w = p.bx2 - p.bx1 + 1;
    r.h = p.by2 - p.by1 + 1;
    r.mask.assign(size_t(r.w) * size_t(r.h), 1);
    r.note = p.note;
    return r;
}

studio::grabcut_result grabcut_run(const grabcut_plan& p, const uint8_t* rgb) {
    studio::grabcut_result out;
    if (!p.error.empty()) {
        out.error = p.error;
        return out;
    }
    if (p.box_is_mask) return grabcut_box_result(p);
    result<aff::grabcut_work_mask> m = aff::grabcut_run_work(p, rgb, aff::grabcut_options{});
    if (!m) {
        out.error = m.error().message;
        return out;
    }
    if (m->box_fallback) {
        grabcut_plan q = p;
        q.note = m->note;
        return grabcut_box_result(q);
    }
    out.x0 = p.cx;
    out.y0 = p.cy;
    out.w = p.cw;
    out.h = p.ch;
    out.note = m->note;
    out.mask = std::move(m->m);
    return out;
}

}  // namespace aff::web
