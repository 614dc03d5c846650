// GrabCut as an image_segmenter; the steps are listed in grabcut.h.
#include "backends/grabcut.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace aff::native {

grabcut_segmenter::grabcut_segmenter(const grabcut_options& opt) : opt_(opt) {}
grabcut_segmenter::~grabcut_segmenter() = default;

status grabcut_segmenter::set_image(const uint8_t* rgb, int width, int height, std::string_view /*key*/) {
    if (!rgb || width <= 0 || height <= 0)
        return make_error(errc::invalid_argument,
                          "grabcut: set_image needs an RGB image with a positive width and height");
    rgb_.assign(rgb, rgb + size_t(width) * size_t(height) * 3);
    width_ = width;
    height_ = height;
    return ok();
}

result<seg_result> grabcut_segmenter::segment(const seg_request& req) {
    note_.clear();
    if (rgb_.empty())
        return make_error(errc::invalid_argument,
                          "grabcut: segment() before set_image(): set an image first");
    if (req.candidate > 0)
        return make_error(errc::invalid_argument, "grabcut: has one candidate (index 0); candidate " +
                                                      std::to_string(req.candidate) + " was asked for");
    // Steps 1-3 (shared/grabcut/grabcut_region.h): the box, the seeds, the work region.
    result<grabcut_plan> plan = grabcut_plan_make(width_, height_, req.points, req.labels, req.box, opt_);
    if (!plan) return plan.error();
    const grabcut_plan& p = *plan;
    note_ = p.note;

    seg_result out;
    out.m = mask(width_, height_);
    out.chosen = 0;
    auto paste = [&](const std::vector<uint8_t>& region) {
        for (int y = 0; y < p.ch; ++y)
            std::memcpy(out.m.data() + size_t(p.cy + y) * size_t(width_) + size_t(p.cx),
                        region.data() + size_t(y) * size_t(p.cw), size_t(p.cw));
    };
    if (p.box_is_mask) {  // 2. tiny boxes: the box is the mask
        for (int y = p.by1; y <= p.by2; ++y)
            std::memset(out.m.data() + size_t(y) * size_t(width_) + size_t(p.bx1), 1, size_t(p.bx2 - p.bx1 + 1));
        return out;
    }
    // The work image: the region, downscaled (INTER_AREA) when longer than max_side.
    cv::Mat work;
    try {
        cv::Mat full(height_, width_, CV_8UC3, rgb_.data());
        if (p.s < 1.0)
            cv::resize(full(cv::Rect(p.cx, p.cy, p.cw, p.ch)), work, cv::Size(p.sw, p.sh), 0, 0, cv::INTER_AREA);
        else
            work = full(cv::Rect(p.cx, p.cy, p.cw, p.ch)).clone();
    } catch (const cv::Exception& e) {
        return make_error(errc::unsupported, std::string("grabcut: OpenCV failed: ") + e.what());
    }
    // Steps 4-7, pasted back into an all-zero mask of the image's size.
    result<grabcut_work_mask> m = grabcut_run_work(p, work.data, opt_);
    if (!m) return m.error();
    note_ = m->note;
    paste(m->m);
    return out;
}

std::unique_ptr<grabcut_segmenter> grabcut_create(const grabcut_options& opt) {
    return std::make_unique<grabcut_segmenter>(opt);
}

}  // namespace aff::native
