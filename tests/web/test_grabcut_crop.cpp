// test_grabcut_crop.cpp - the browser's GrabCut (web/studio/grabcut_crop.h: a plan without pixels, then
// cv::grabCut on the cropped work image) gives the SAME mask as the native backend
// (native/backends/grabcut.h, what `affordance segment --segmenter grabcut` and the native window run),
// compiled natively against Debian's OpenCV. The work image is cropped here as the native backend crops
// it (a copy, or INTER_AREA when the region is longer than 512 px); in the browser bridge.js crops with
// drawImage instead, so only the downscaled case may differ there. Real sample images (assets/sample),
// boxes with positive and negative clicks, a tiny box and a box with no background.
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "aff/image.h"
#include "aff/mask.h"
#include "backends/grabcut.h"
#include "check.h"
#include "grabcut_crop.h"

namespace {

aff::rgb_image load(const std::string& rel) {
    std::ifstream f(std::string(AFF_SAMPLE_DIR) + "/" + rel, std::ios::binary);
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    auto r = aff::image_decode_rgb(bytes.data(), bytes.size());
    return r ? std::move(*r) : aff::rgb_image();
}

// The web path: plan, crop (as the native backend does), run, paste the region into a full mask.
aff::mask web_mask(const aff::rgb_image& im, const aff::studio::grabcut_request& req, aff::web::grabcut_plan* out_plan) {
    aff::web::grabcut_plan p = aff::web::grabcut_plan_make(req);
    if (out_plan) *out_plan = p;
    aff::studio::grabcut_result r;
    if (p.box_is_mask) {
        r = aff::web::grabcut_box_result(p);
    } else {
        cv::Mat full(im.height, im.width, CV_8UC3, const_cast<uint8_t*>(im.pixels.data()));
        cv::Mat work;
        if (p.s < 1.0) cv::resize(full(cv::Rect(p.cx, p.cy, p.cw, p.ch)), work, cv::Size(p.sw, p.sh), 0, 0, cv::INTER_AREA);
        else work = full(cv::Rect(p.cx, p.cy, p.cw, p.ch)).clone();
        r = aff::web::grabcut_run(p, work.data);
    }
    aff::mask m(im.width, im.height);
    if (!r.error.empty()) return aff::mask();
    for (int y = 0; y < r.h; ++y)
        for (int x = 0; x < r.w; ++x)
            m.data()[size_t(r.y0 + y) * size_t(im.width) + size_t(r.x0 + x)] = r.mask[size_t(y) * size_t(r.w) + size_t(x)];
    return m;
}

aff::mask native_mask(const aff::rgb_image& im, const aff::studio::grabcut_request& req) {
    auto seg = aff::native::grabcut_create();
    if (!seg->set_image(im.pixels.data(), im.width, im.height, "")) return aff::mask();
    aff::seg_request sr;
    if (req.has_box) sr.box = aff::box{req.box[0], req.box[1], req.box[2], req.box[3]};
    for (size_t k = 0; k < req.labels.size(); ++k) {
        sr.points.push_back({req.points[2 * k], req.points[2 * k + 1]});
        sr.labels.push_back(req.labels[k]);
    }
    auto r = seg->segment(sr);
    return r ? std::move(r->m) : aff::mask();
}

int64_t differing(const aff::mask& a, const aff::mask& b) {
    if (a.size() != b.size()) return -1;
    int64_t n = 0;
    for (size_t i = 0; i < size_t(a.width()) * size_t(a.height()); ++i) n += (a.data()[i] != 0) != (b.data()[i] != 0);
    return n;
}

aff::studio::grabcut_request request(int w, int h, double x1, double y1, double x2, double y2) {
    aff::studio::grabcut_request q;
    q.image_path = "/api/image?id=x";
    q.width = w;
    q.height = h;
    q.has_box = true;
    q.box[0] = x1, q.box[1] = y1, q.box[2] = x2, q.box[3] = y2;
    return q;
}

}  // namespace

TEST(the_browser_grabcut_equals_the_native_backend_on_the_sample_images) {
    // {image, box half-side as a fraction of the image, with clicks}: small boxes (the work region is
    // used as is) on two images, with and without clicks, and one large box (the work region is longer
    // than 512 px: downscaled) with a positive and a negative click.
    struct case_ {
        const char* image;
        double f;
        bool clicks;
    };
    int compared = 0, downscaled = 0;
    for (const case_ c : {case_{"images/mug.png", 0.15, false}, case_{"images/mug.png", 0.15, true},
                          case_{"images/knife.png", 0.15, true}, case_{"images/mug.png", 0.36, true}}) {
        const aff::rgb_image im = load(c.image);
        CHECK(im.width > 0);
        if (im.width == 0) continue;
        const int W = im.width, H = im.height;
        const double f = c.f;
        auto q = request(W, H, W * (0.5 - f), H * (0.5 - f), W * (0.5 + f), H * (0.5 + f));
        if (c.clicks) {
            q.points = {double(W / 2), double(H / 2), W * (0.5 - f) + 4, H * (0.5 - f) + 4};  // near a corner
            q.labels = {1, 0};
        }
        aff::web::grabcut_plan p;
        const aff::mask a = web_mask(im, q, &p), b = native_mask(im, q);
        CHECK(a.width() == W && b.width() == W);
        CHECK_EQ(differing(a, b), 0);
        const int64_t area = aff::mask_area(a.view());
        const int64_t box_area = int64_t(p.bx2 - p.bx1 + 1) * (p.by2 - p.by1 + 1);
        CHECK(area > 0 && area < box_area);  // GrabCut found something, and not just the box
        ++compared;
        downscaled += p.s < 1.0;
    }
    CHECK_EQ(compared, 4);
    CHECK_EQ(downscaled, 1);
}

TEST(tiny_boxes_and_bad_requests) {
    const aff::rgb_image im = load("images/mug.png");
    CHECK(im.width > 0);
    if (im.width == 0) return;
    auto q = request(im.width, im.height, 100, 100, 101, 140);  // 2 px wide: the box is the mask
    aff::web::grabcut_plan p;
    const aff::mask a = web_mask(im, q, &p), b = native_mask(im, q);
    CHECK(p.box_is_mask);
    CHECK_EQ(aff::mask_area(a.view()), 2 * 41);
    CHECK_EQ(differing(a, b), 0);
    aff::studio::grabcut_request none = request(im.width, im.height, 0, 0, 0, 0);
    none.has_box = false;
    none.points = {10, 10};
    none.labels = {0};
    CHECK(aff::web::grabcut_plan_make(none).error.find("needs a box") != std::string::npos);
    none.points = {10};
    CHECK(aff::web::grabcut_plan_make(none).error.find("expected 2 per label") != std::string::npos);
    aff::studio::grabcut_request nosize;
    CHECK(!aff::web::grabcut_plan_make(nosize).error.empty());
    CHECK(!aff::web::grabcut_run(aff::web::grabcut_plan_make(nosize), nullptr).error.empty());
    // A point without a box: the square stand-in, as natively.
    aff::studio::grabcut_request pt = request(im.width, im.height, 0, 0, 0, 0);
    pt.has_box = false;
    pt.points = {320, 240};
    pt.labels = {1};
    const aff::mask c = web_mask(im, pt, nullptr), d = native_mask(im, pt);
    CHECK_EQ(differing(c, d), 0);
}

AFF_TEST_MAIN()
