// test_session_grabcut.cpp - the SAM tool's GrabCut fallback (shared/studio/session.h sam_uses_grabcut):
// when the review server has no SAM model and the host has GrabCut (host.h grabcut), boxes and clicks go
// to the host's GrabCut in ORIGINAL pixels and its region mask becomes the edit mask, saved with
// mask_source "grabcut". The host is fixture_host.h with an ANALYTIC GrabCut: the answer is the box,
// shrunk by 3 pixels on each side, minus a 5 x 5 square around each negative click, returned as the
// region of the box (so a wrongly pasted region shows up as a wrong area or a wrong pixel).
#include <algorithm>
#include <cmath>

#include "aff/mask.h"
#include "check.h"
#include "fixture_host.h"
#include "studio/session.h"

using aff::studio::session;
using aff::studio::session_options;
using aff::studio::tool;
using fixture::json;

namespace {

class grabcut_host : public fixture::host {
public:
    using fixture::host::host;
    std::string gc_unavailable;  // "" = GrabCut available
    std::vector<aff::studio::grabcut_request> gc_requests;
    std::string fail_next;       // answer the next run with this error
    bool bad_region_next = false;

    std::string grabcut_unavailable_reason() const override { return gc_unavailable; }
    void grabcut(const aff::studio::grabcut_request& req,
                 std::function<void(aff::studio::grabcut_result)> done) override {
        gc_requests.push_back(req);
        aff::studio::grabcut_result r;
        if (!fail_next.empty()) {
            r.error = fail_next;
            fail_next.clear();
        } else if (bad_region_next) {
            bad_region_next = false;
            r.x0 = req.width - 2;
            r.y0 = 0;
            r.w = 10;
            r.h = 1;
            r.mask.assign(10, 1);
        } else {
            const int x1 = int(req.box[0]), y1 = int(req.box[1]), x2 = int(req.box[2]), y2 = int(req.box[3]);
            r.x0 = x1;
            r.y0 = y1;
            r.w = x2 - x1 + 1;
            r.h = y2 - y1 + 1;
            r.mask.assign(size_t(r.w) * size_t(r.h), 0);
            for (int y = y1 + 3; y <= y2 - 3; ++y)
                for (int x = x1 + 3; x <= x2 - 3; ++x) {
                    bool neg = false;
                    for (size_t k = 0; k < req.labels.size(); ++k)
                        if (req.labels[k] == 0 && std::abs(x - req.points[2 * k]) <= 2 && std::abs(y - req.points[2 * k + 1]) <= 2)
                            neg = true;
                    r.mask[size_t(y - y1) * size_t(r.w) + size_t(x - x1)] = neg ? 0 : 1;
                }
            r.note = "analytic";
        }
        r.millis = 7;
        gc_pending_.push_back([done, r] { done(r); });
    }
    void poll() override {
        fixture::host::poll();
        std::vector<std::function<void()>> now;
        now.swap(gc_pending_);
        for (auto& f : now) f();
    }

private:
    std::vector<std::function<void()>> gc_pending_;
};

session_options opts() {
    session_options o;
    o.user = "ann";
    o.client = "tab-gc";
    return o;
}
void settle(session& s, int rounds = 8) {
    for (int i = 0; i < rounds; ++i) s.update();
}
json state(const session& s) { return json::parse(s.state_json()); }

}  // namespace

TEST(without_sam_the_sam_tool_runs_grabcut_on_the_box_and_clicks) {
    grabcut_host h(AFF_SAMPLE_DIR);  // sam_contract "": the server has no SAM model
    session s(h, opts());
    settle(s);
    s.open(8);  // spoon_handle, 900 x 600, no prediction
    settle(s);
    CHECK(s.sam_uses_grabcut());
    CHECK_EQ(s.sam_unavailable(), "");
    s.set_tool(tool::sam);
    CHECK(s.current_tool() == tool::sam);
    json st = state(s);
    CHECK_EQ(st["sam"]["available"], true);
    CHECK_EQ(st["sam"]["backend"], "grabcut");
    CHECK(st["sam"]["contract"].is_null());

    // A box drag (corners in any order, fractional: floored) -> one GrabCut run in original pixels.
    s.sam_box({300.7, 250.2, 100.4, 50.9});
    CHECK(s.sam_busy());
    settle(s);
    CHECK(!s.sam_busy());
    CHECK_EQ(h.gc_requests.size(), size_t(1));
    if (h.gc_requests.size() != 1) return;
    const auto r1 = h.gc_requests[0];
    CHECK_EQ(r1.image_path, "/api/image?id=spoon_handle");
    CHECK(r1.width == 900 && r1.height == 600);
    CHECK(r1.has_box);
    CHECK(r1.box[0] == 100 && r1.box[1] == 50 && r1.box[2] == 300 && r1.box[3] == 250);
    CHECK(r1.labels.empty());
    CHECK(s.editing());
    // The box 201 x 201 shrunk by 3 on each side: 195 x 195.
    CHECK_EQ(s.edit_area(), 195 * 195);
    CHECK_EQ(s.edit_area(), aff::mask_area(s.edit_mask().view()));
    CHECK_EQ(int(s.edit_mask().data()[size_t(53) * 900 + 103]), 1);   // the region pasted at (100, 50)
    CHECK_EQ(int(s.edit_mask().data()[size_t(52) * 900 + 103]), 0);
    CHECK_EQ(int(s.edit_mask().data()[size_t(247) * 900 + 297]), 1);
    CHECK_EQ(int(s.edit_mask().data()[size_t(248) * 900 + 297]), 0);
    CHECK_EQ(s.edit_source(), "grabcut");
    st = state(s);
    CHECK_EQ(st["sam"]["chosen"].get<int>(), 0);
    CHECK_EQ(st["sam"]["candidates"].size(), size_t(0));
    CHECK_EQ(st["sam"]["decode_ms"].get<double>(), 7.0);
    CHECK_EQ(st["sam"]["note"], "analytic");
    CHECK_EQ(st["sam"]["edit_source"], "grabcut");

    // A negative click keeps the box and adds a background seed.
    s.sam_click({200.5, 150.5}, false);
    settle(s);
    CHECK_EQ(h.gc_requests.size(), size_t(2));
    if (h.gc_requests.size() != 2) return;
    const auto r2 = h.gc_requests[1];
    CHECK(r2.has_box && r2.box[0] == 100 && r2.box[3] == 250);
    CHECK(r2.labels.size() == 1 && r2.labels[0] == 0);
    CHECK(r2.points.size() == 2 && r2.points[0] == 200 && r2.points[1] == 150);
    CHECK_EQ(s.edit_area(), 195 * 195 - 25);
    CHECK_EQ(s.sam_clicks(), 1);
    // Undo goes back to the box's answer.
    CHECK(s.sam_undo());
    CHECK_EQ(s.edit_area(), 195 * 195);
    s.sam_click({200, 150}, false);
    settle(s);
    CHECK_EQ(s.edit_area(), 195 * 195 - 25);

    // Saving posts the mask with mask_source "grabcut".
    CHECK(s.save_fix());
    settle(s);
    CHECK_EQ(h.journal.size(), size_t(1));
    if (h.journal.empty()) return;
    CHECK_EQ(h.journal[0]["mask_source"], "grabcut");
    auto m = aff::rle_parse_json(h.journal[0]["mask"].dump());
    CHECK(m && m->width == 900 && m->height == 600 && int64_t(aff::rle_area(*m)) == 195 * 195 - 25);
}

TEST(grabcut_errors_and_bad_regions_are_said_not_applied) {
    grabcut_host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    s.open(8);
    settle(s);
    s.set_tool(tool::sam);
    // A negative click alone gives GrabCut nothing to work on: said, no run.
    s.sam_click({50, 50}, false);
    settle(s);
    CHECK(h.gc_requests.empty());
    CHECK(s.sam_error().find("GrabCut needs a box") != std::string::npos);
    s.sam_clear();
    h.fail_next = "OpenCV failed: boom";
    s.sam_box({10, 10, 60, 60});
    settle(s);
    CHECK_EQ(s.sam_error(), "GrabCut: OpenCV failed: boom");
    CHECK_EQ(s.edit_area(), 0);
    h.bad_region_next = true;
    s.sam_box({10, 10, 61, 61});
    settle(s);
    CHECK(s.sam_error().find("does not fit the 900x600 image") != std::string::npos);
    CHECK_EQ(s.edit_area(), 0);
    s.sam_box({10, 10, 62, 62});
    settle(s);
    CHECK_EQ(s.sam_error(), "");
    CHECK_EQ(s.edit_area(), 47 * 47);
}

TEST(sam_stays_first_and_no_grabcut_keeps_the_old_message) {
    // The server has SAM: the tool uses SAM, not GrabCut.
    grabcut_host h(AFF_SAMPLE_DIR);
    h.sam_contract = "sam2";
    session s(h, opts());
    settle(s);
    CHECK(!s.sam_uses_grabcut());
    CHECK_EQ(s.sam_backend(), "sam2");
    s.set_tool(tool::sam);
    s.sam_box({10, 10, 60, 60});
    settle(s);
    CHECK(h.gc_requests.empty());
    CHECK_EQ(h.sam_requests.size(), size_t(1));
    const json st = state(s);  // a named copy: CHECK_EQ keeps references to its operands
    CHECK_EQ(st["sam"]["backend"], "sam2");
    // Neither SAM nor GrabCut: unavailable, and the message says both.
    grabcut_host h2(AFF_SAMPLE_DIR);
    h2.gc_unavailable = "no OpenCV here";
    session s2(h2, opts());
    settle(s2);
    CHECK(!s2.sam_uses_grabcut());
    CHECK(s2.sam_unavailable().find("no SAM model") != std::string::npos);
    CHECK(s2.sam_unavailable().find("no OpenCV here") != std::string::npos);
    CHECK(state(s2)["sam"]["backend"].is_null());
    s2.set_tool(tool::sam);
    s2.sam_box({10, 10, 60, 60});
    settle(s2);
    CHECK(h2.gc_requests.empty());
}

AFF_TEST_MAIN()
