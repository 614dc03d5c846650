// test_session.cpp - the studio's logic (shared/studio/session.h) driven through a host that answers
// the review API from the real assets/sample files (fixture_host.h). Expected coordinates are computed
// by hand from the reference rules (docs/formats.md: x' = int(x * W / 840 + 0.5); sam-onnx.md frames).
#include <cmath>

#include "aff/mask.h"
#include "aff/overlay.h"
#include "check.h"
#include "fixture_host.h"
#include "studio/session.h"

using aff::studio::session;
using aff::studio::session_options;
using aff::studio::tool;
using fixture::json;

namespace {

session_options opts() {
    session_options o;
    o.user = "ann";
    o.client = "tab-test";
    return o;
}
void settle(session& s, int rounds = 8) {
    for (int i = 0; i < rounds; ++i) s.update();
}
json state(const session& s) { return json::parse(s.state_json()); }
aff::rle pred_mask(const fixture::host& h, const std::string& id) {
    return aff::rle_parse_json(h.predictions.at(id)["masks"][0].dump()).value();
}
// Advances the host clock past the poll interval and lets the poll land.
void next_poll(fixture::host& h, session& s) {
    h.clock_ms += 2100;
    settle(s);
}

}  // namespace

TEST(loads_the_sample_and_maps_answer_items_to_original_pixels) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    CHECK(!s.ready());
    settle(s);
    CHECK(s.ready());
    CHECK_EQ(s.error(), "");
    CHECK_EQ(s.rows().size(), size_t(15));
    CHECK_EQ(s.current(), 0);
    const auto* d = s.detail();
    CHECK(d != nullptr);
    if (!d) return;
    CHECK_EQ(d->id, "mug_handle");
    CHECK_EQ(d->items.size(), size_t(1));
    CHECK_EQ(d->items_source, "answer");
    CHECK_EQ(d->coords, "model840");
    // bbox_2d [484,319,583,610], point_2d [564,493] in 840 space, image 640 x 480 (hand computed).
    CHECK(d->items[0].has_box && d->items[0].has_point);
    CHECK_EQ(d->items[0].box.x1, 369.0);
    CHECK_EQ(d->items[0].box.y1, 182.0);
    CHECK_EQ(d->items[0].box.x2, 444.0);
    CHECK_EQ(d->items[0].box.y2, 349.0);
    CHECK_EQ(d->items[0].pt.x, 430.0);
    CHECK_EQ(d->items[0].pt.y, 282.0);
    CHECK(d->gt.has_value());
    CHECK(d->has_eval);
    CHECK(d->has_response);
    CHECK(d->parsed.think.state == aff::block_state::complete);
    const aff::rle p = pred_mask(h, "mug_handle");
    CHECK(s.shown_prediction() == p);
    json st = state(s);
    CHECK_EQ(st["current"]["mask_area"].get<uint64_t>(), aff::rle_area(p));
    CHECK_EQ(st["current"]["id"], "mug_handle");
    CHECK_EQ(st["current"]["has_gt"], true);
    CHECK(st["current"]["iou"].is_number());
    CHECK(s.image_texture().id != 0);
    CHECK_EQ(s.image_texture().width, 640);
    CHECK(s.overlay_texture() != 0);
}

TEST(missing_prediction_and_cut_off_answer_are_shown_not_fatal) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    s.open(8);  // spoon_handle: no prediction
    settle(s);
    CHECK(s.detail() && !s.detail()->has_prediction);
    CHECK_EQ(state(s)["current"]["mask_area"].get<int>(), 0);
    s.open(14);  // toothbrush_handle: the response is cut off before <answer>
    settle(s);
    CHECK(s.detail() && s.detail()->has_response && s.detail()->items.empty());
    CHECK(!s.detail()->parsed.notes.empty());
}

TEST(a_judge_object_is_shown_as_verdict_score_decision_and_reason) {
    fixture::host h(AFF_SAMPLE_DIR);
    // what `affordance judge` writes into a prediction line (docs/engine.md)
    h.predictions["mug_handle"]["judge"] = json{{"verdict", "reject"}, {"score", 2.5}, {"reason", "the mask covers the body"},
                                              {"judge", "geometric@1"}, {"decision", "reject"}};
    h.predictions["knife_handle"]["judge"] = "accept";
    session s(h, opts());
    settle(s);
    CHECK(s.detail() != nullptr);
    if (!s.detail()) return;
    CHECK_EQ(s.detail()->judge, "reject (score 2.5/10) -> reject [geometric@1]: the mask covers the body");
    s.open(1);
    settle(s);
    CHECK(s.detail() && s.detail()->judge == "accept");
}

TEST(navigation_wraps_and_next_undecided_skips_decided_samples) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    s.next();
    CHECK_EQ(s.current(), 1);
    s.prev();
    s.prev();
    CHECK_EQ(s.current(), 14);
    s.open(0);
    CHECK(s.decide(aff::verdict::accept));
    s.next();
    CHECK(s.decide(aff::verdict::reject));
    s.open(0);
    CHECK(s.next_undecided());
    CHECK_EQ(s.current(), 2);
    // With a text filter the order is the filtered one.
    s.filter().text = "KNIFE";
    s.filter_changed();
    CHECK_EQ(s.filtered().size(), size_t(2));
    s.open(0);  // not in the filter
    s.next();
    CHECK_EQ(s.current(), 1);
    s.next();
    CHECK_EQ(s.current(), 2);
    s.next();
    CHECK_EQ(s.current(), 1);
    CHECK(s.next_undecided());  // knife_handle is decided: knife_blade
    CHECK_EQ(s.current(), 2);
    CHECK(!s.next_undecided());  // the only other one is decided
}

TEST(decisions_are_posted_at_once_and_undo_redo_post_restoring_lines) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    CHECK(s.decide(aff::verdict::accept));
    CHECK_EQ(s.pending(), size_t(1));
    settle(s);
    CHECK_EQ(s.pending(), size_t(0));
    CHECK_EQ(h.journal.size(), size_t(1));
    CHECK_EQ(h.journal[0]["id"], "mug_handle");
    CHECK_EQ(h.journal[0]["item"].get<int>(), -1);
    CHECK_EQ(h.journal[0]["verdict"], "accept");
    CHECK_EQ(h.journal[0]["user"], "ann");
    CHECK_EQ(h.journal[0]["client"], "tab-test");
    CHECK(h.journal[0]["time_ms"].get<int64_t>() > 1600000000000LL);
    CHECK(!s.decide(aff::verdict::accept));  // nothing changed: nothing posted
    s.select(0);
    s.note_buffer() = "wrong part";
    CHECK(s.decide(aff::verdict::reject));
    settle(s);
    CHECK_EQ(h.journal.size(), size_t(2));
    CHECK_EQ(h.journal[1]["item"].get<int>(), 0);
    CHECK_EQ(h.journal[1]["note"], "wrong part");
    CHECK(s.undo());
    settle(s);
    CHECK_EQ(h.journal.size(), size_t(3));
    CHECK_EQ(h.journal[2]["item"].get<int>(), 0);
    CHECK_EQ(h.journal[2]["verdict"], "none");
    CHECK_EQ(h.journal[2]["note"], "");
    CHECK(s.target(0).v == aff::verdict::none);
    s.open(5);  // undo jumps back to the sample it changes
    CHECK(s.undo());
    CHECK_EQ(s.current(), 0);
    settle(s);
    CHECK_EQ(h.journal[3]["item"].get<int>(), -1);
    CHECK_EQ(h.journal[3]["verdict"], "none");
    CHECK_EQ(s.decided(), size_t(0));
    CHECK(s.redo());
    settle(s);
    CHECK_EQ(h.journal[4]["verdict"], "accept");
    CHECK_EQ(s.decided(), size_t(1));
    CHECK_EQ(h.posts_invalid, 0);
    next_poll(h, s);
    CHECK_EQ(s.last_seq(), 5);
    CHECK(s.status_of(0) == aff::review_status::accepted);
    CHECK_EQ(state(s)["journal"]["last_seq"].get<int>(), 5);
}

TEST(start_replays_the_journal_and_polling_sees_other_tabs) {
    fixture::host h(AFF_SAMPLE_DIR);
    aff::decision a;
    a.id = "knife_handle";
    a.v = aff::verdict::accept;
    h.append(a);
    aff::decision b;
    b.id = "mug_handle";
    b.item = 0;
    b.v = aff::verdict::needs_fix;
    b.note = "tip only";
    h.append(b);
    session s(h, opts());
    settle(s);
    CHECK(s.status_of(1) == aff::review_status::accepted);
    CHECK(s.target(0).v == aff::verdict::needs_fix);
    CHECK_EQ(s.last_seq(), 2);
    CHECK_EQ(s.note_buffer(), "");
    s.select(0);
    CHECK_EQ(s.note_buffer(), "tip only");
    aff::decision c;
    c.id = "knife_blade";
    c.v = aff::verdict::reject;
    h.append(c);
    CHECK(s.status_of(2) == aff::review_status::undecided);
    next_poll(h, s);
    CHECK(s.status_of(2) == aff::review_status::rejected);
    CHECK_EQ(s.last_seq(), 3);
    bool polled_since = false;
    for (const std::string& g : h.gets) polled_since = polled_since || g == "/api/decisions?since=2";
    CHECK(polled_since);
}

TEST(a_failed_post_is_retried_and_the_journal_keeps_the_order) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    h.fail_next_posts = 1;
    s.decide(aff::verdict::accept);
    settle(s);
    CHECK_EQ(s.failed(), size_t(1));
    CHECK(s.status_of(0) == aff::review_status::accepted);  // shown while it is retried
    CHECK(!s.journal_error().empty());
    s.select(0);
    s.decide(aff::verdict::reject);
    settle(s);
    CHECK_EQ(s.pending(), size_t(1));  // waits behind the failed one
    CHECK_EQ(h.journal.size(), size_t(0));
    CHECK_EQ(state(s)["journal"]["failed"].get<int>(), 1);
    h.clock_ms += 2500;
    settle(s);
    CHECK_EQ(s.failed(), size_t(0));
    CHECK_EQ(s.pending(), size_t(0));
    CHECK_EQ(h.journal.size(), size_t(2));
    if (h.journal.size() == 2) {
        CHECK_EQ(h.journal[0]["item"].get<int>(), -1);
        CHECK_EQ(h.journal[1]["item"].get<int>(), 0);
    }
}

TEST(a_refused_post_is_not_shown_as_saved_and_can_be_retried) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    h.reject_next_posts = 1;
    s.decide(aff::verdict::accept);
    settle(s);
    CHECK_EQ(s.failed(), size_t(1));
    CHECK(s.status_of(0) == aff::review_status::undecided);  // resynced from the journal
    CHECK(s.journal_error().find("refused") != std::string::npos);
    s.retry_failed();
    settle(s);
    CHECK_EQ(s.failed(), size_t(0));
    CHECK_EQ(h.journal.size(), size_t(1));
    CHECK(s.status_of(0) == aff::review_status::accepted);
}

TEST(filters_and_sorting_through_the_list) {
    fixture::host h(AFF_SAMPLE_DIR);
    h.rewards["kettle_spout"] = {{"total", 1.5}, {"terms", {{"format", 1.0}, {"accuracy", 0.5}}}};
    h.rewards["cup_opening"] = {{"total", 0.25}, {"terms", json::object()}};
    session s(h, opts());
    settle(s);
    for (int r : {3, 4, 9}) {
        s.open(r);
        s.decide(aff::verdict::accept);
    }
    s.filter().statuses = 1u << int(aff::review_status::accepted);
    s.filter_changed();
    CHECK_EQ(s.filtered().size(), size_t(3));
    s.filter().statuses = 0;
    s.filter().key = aff::sort_key::iou;
    s.filter().descending = true;
    s.filter_changed();
    const auto f = s.filtered();
    CHECK_EQ(f.size(), size_t(15));
    double last = 2;
    bool unknown_seen = false;
    for (int i : f) {
        const double iou = s.rows()[size_t(i)].iou;
        if (iou < 0) {
            unknown_seen = true;
            continue;
        }
        CHECK(!unknown_seen);  // unknown IoUs sort last
        CHECK(iou <= last);
        last = iou;
    }
    CHECK_EQ(s.rows()[size_t(f.back())].id, "spoon_handle");
    // The cache: editing the filter without filter_changed() changes nothing.
    s.filter().text = "kettle";
    CHECK_EQ(s.filtered().size(), size_t(15));
    s.filter_changed();
    CHECK_EQ(s.filtered().size(), size_t(2));
    s.filter().text.clear();
    s.filter_extra().reward_set = true;
    s.filter_extra().reward_min = 1;
    s.filter_extra().reward_max = 2;
    s.filter_changed();
    CHECK_EQ(s.filtered().size(), size_t(1));
    s.open(s.filtered()[0]);
    settle(s);
    CHECK(s.detail() && s.detail()->has_reward);
    if (s.detail()) {
        CHECK_EQ(s.detail()->reward_total, 1.5);
        CHECK_EQ(s.detail()->reward_terms.size(), size_t(2));
    }
}

TEST(ten_thousand_rows_filter_and_navigate) {
    fixture::host h(AFF_SAMPLE_DIR);
    const json base = h.samples[0];
    h.samples.clear();
    for (int i = 0; i < 10000; ++i) {
        json s = base;
        s["id"] = "s" + std::to_string(i);
        s["object"] = i % 3 == 0 ? "mug" : "cup";
        h.samples.push_back(s);
    }
    session s(h, opts());
    settle(s);
    CHECK_EQ(s.rows().size(), size_t(10000));
    s.filter().object = "mug";
    s.filter_changed();
    CHECK_EQ(s.filtered().size(), size_t(3334));
    s.filter().text = "s999";  // s999, s9990..s9999: object mug when i % 3 == 0
    s.filter_changed();
    CHECK_EQ(s.filtered().size(), size_t(5));  // s999, s9990..s9999 with i % 3 == 0: 999, 9990, 9993, 9996, 9999
    s.next();
    CHECK_EQ(s.rows()[size_t(s.current())].id, "s999");
}

TEST(sam_unavailable_is_said_and_clicks_do_nothing) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    s.set_tool(tool::sam);
    CHECK(!s.sam_unavailable().empty());
    json st = state(s);
    CHECK_EQ(st["sam"]["available"], false);
    CHECK(!st["sam"]["reason"].get<std::string>().empty());
    s.sam_click({100, 100}, true);
    CHECK(h.sam_requests.empty());
    CHECK(!s.sam_error().empty());
    fixture::host h2(AFF_SAMPLE_DIR);
    h2.sam_contract = "sam2";
    h2.unavailable = "the decoder model could not be loaded: bad.onnx";
    session s2(h2, opts());
    settle(s2);
    s2.set_tool(tool::sam);
    CHECK_EQ(s2.sam_unavailable(), "the decoder model could not be loaded: bad.onnx");
}

TEST(sam2_prompts_start_from_the_item_and_feed_back_the_chosen_logits) {
    fixture::host h(AFF_SAMPLE_DIR);
    h.sam_contract = "sam2";
    session s(h, opts());
    settle(s);
    s.select(0);
    s.set_tool(tool::sam);
    CHECK(s.sam_seeded());
    settle(s);
    CHECK_EQ(h.sam_requests.size(), size_t(1));
    if (h.sam_requests.size() != 1) return;
    const auto r1 = h.sam_requests[0];  // a copy: the vector grows
    // sam2: stretched, x' = x * 1024 / 640, y' = y * 1024 / 480; box corners first (labels 2, 3).
    CHECK_EQ(r1.point_labels.size(), size_t(3));
    CHECK_EQ(r1.point_labels[0], 2.f);
    CHECK_EQ(r1.point_labels[1], 3.f);
    CHECK_EQ(r1.point_labels[2], 1.f);
    CHECK_NEAR(r1.point_coords[0], 369 * 1.6, 1e-3);
    CHECK_NEAR(r1.point_coords[1], 182 * 1024.0 / 480, 1e-3);
    CHECK_NEAR(r1.point_coords[2], 444 * 1.6, 1e-3);
    CHECK_NEAR(r1.point_coords[3], 349 * 1024.0 / 480, 1e-3);
    CHECK_NEAR(r1.point_coords[4], 430 * 1.6, 1e-3);
    CHECK_NEAR(r1.point_coords[5], 282 * 1024.0 / 480, 1e-3);
    CHECK(r1.mask_input.empty());
    CHECK_EQ(r1.embedding_path, "/api/embedding?id=mug_handle");
    CHECK_EQ(r1.width, 640);
    CHECK_EQ(r1.height, 480);
    const aff::studio::sam_step* top = s.sam_top();
    CHECK(top && top->has_result);
    CHECK_EQ(top->chosen, 1);  // the best score
    CHECK(s.editing());
    // Candidate 1 is the box shrunk by 8 frame pixels (5 px in x, 3.75 px in y): inside / outside.
    CHECK(s.edit_mask().view().at(406, 265));
    CHECK(!s.edit_mask().view().at(369, 182));
    CHECK(!s.edit_mask().view().at(300, 265));
    const int64_t area1 = s.edit_area();
    CHECK_EQ(area1, aff::mask_area(s.edit_mask().view()));
    // A negative click: appended after the box and the seed point; the chosen logits are fed back.
    s.sam_click({100.7, 50.2}, false);
    settle(s);
    CHECK_EQ(h.sam_requests.size(), size_t(2));
    if (h.sam_requests.size() != 2) return;
    const auto r2 = h.sam_requests[1];
    CHECK_EQ(r2.point_labels.size(), size_t(4));
    CHECK_EQ(r2.point_labels[3], 0.f);
    CHECK_NEAR(r2.point_coords[6], 100 * 1.6, 1e-3);
    CHECK_NEAR(r2.point_coords[7], 50 * 1024.0 / 480, 1e-3);
    const auto d1 = fixture::host::analytic_decode(r1);
    const size_t plane = 256 * 256;
    CHECK_EQ(r2.mask_input.size(), plane);
    CHECK(std::equal(r2.mask_input.begin(), r2.mask_input.end(), d1.low_res.begin() + plane));
    CHECK_EQ(s.sam_clicks(), 1);
    // Picking candidate 0 (the unshrunk box) grows the mask.
    CHECK(s.sam_pick(0));
    CHECK(s.edit_area() > area1);
    CHECK(!s.sam_pick(3));
    // Undo of the click, then the seed stays.
    CHECK(s.sam_undo());
    CHECK_EQ(s.sam_clicks(), 0);
    CHECK_EQ(s.edit_area(), area1);
    CHECK(!s.sam_undo());
    // A new click after picking candidate 0 feeds candidate 0 back.
    s.sam_pick(0);
    s.sam_click({420, 300}, true);
    settle(s);
    CHECK_EQ(h.sam_requests.size(), size_t(3));
    if (h.sam_requests.size() == 3)
        CHECK(std::equal(h.sam_requests[2].mask_input.begin(), h.sam_requests[2].mask_input.end(), d1.low_res.begin()));
    s.sam_clear();
    CHECK_EQ(s.sam_steps().size(), size_t(1));
    const int64_t area_saved = s.edit_area();
    // Saving: an accept with the mask, RLE of the original size, source "sam2", for item 0.
    CHECK(s.save_fix());
    settle(s);
    CHECK_EQ(h.journal.size(), size_t(1));
    if (h.journal.size() != 1) return;
    const json& line = h.journal[0];
    CHECK_EQ(line["item"].get<int>(), 0);
    CHECK_EQ(line["verdict"], "accept");
    CHECK_EQ(line["mask_source"], "sam2");
    auto m = aff::rle_parse_json(line["mask"].dump());
    CHECK(m.has_value());
    if (m) {
        CHECK_EQ(m->height, 480);
        CHECK_EQ(m->width, 640);
        CHECK(aff::rle_validate(*m).has_value());
        CHECK_EQ(int64_t(aff::rle_area(*m)), area_saved);
    }
    CHECK(!s.editing());
    CHECK(s.current_tool() == tool::view);
    CHECK(s.status_of(0) == aff::review_status::fixed);
    // The shown prediction now uses the fix (the sample has no item masks: prediction union + fix).
    CHECK_EQ(int64_t(aff::rle_area(s.shown_prediction())) >= area_saved, true);
}

TEST(sam1_prompts_follow_the_official_order_and_padding) {
    fixture::host h(AFF_SAMPLE_DIR);
    h.sam_contract = "sam";
    session s(h, opts());
    settle(s);
    s.set_tool(tool::sam);  // whole sample: no seed
    CHECK(!s.sam_seeded());
    CHECK(h.sam_requests.empty());
    s.sam_click({50, 60}, true);
    settle(s);
    CHECK_EQ(h.sam_requests.size(), size_t(1));
    if (h.sam_requests.empty()) return;
    // sam1: long side 1024 (640 x 480 -> 1024 x 768), x' = x * 1024 / 640, y' = y * 768 / 480; one
    // padding point (0, 0, -1) without a box.
    const auto r1 = h.sam_requests[0];
    CHECK_EQ(r1.point_labels.size(), size_t(2));
    CHECK_EQ(r1.point_labels[1], -1.f);
    CHECK_NEAR(r1.point_coords[0], 80, 1e-4);
    CHECK_NEAR(r1.point_coords[1], 96, 1e-4);
    CHECK_EQ(r1.point_coords[2], 0.f);
    s.sam_box({100, 200, 10, 20});  // corners in any order
    settle(s);
    CHECK_EQ(h.sam_requests.size(), size_t(2));
    if (h.sam_requests.size() != 2) return;
    const auto r2 = h.sam_requests[1];
    CHECK_EQ(r2.point_labels.size(), size_t(3));  // click, then TL, BR; no padding with a box
    CHECK_EQ(r2.point_labels[0], 1.f);
    CHECK_EQ(r2.point_labels[1], 2.f);
    CHECK_EQ(r2.point_labels[2], 3.f);
    CHECK_NEAR(r2.point_coords[2], 16, 1e-4);
    CHECK_NEAR(r2.point_coords[3], 32, 1e-4);
    CHECK_NEAR(r2.point_coords[4], 160, 1e-4);
    CHECK_NEAR(r2.point_coords[5], 320, 1e-4);
    CHECK_EQ(r2.mask_input.size(), size_t(256 * 256));
    json st = state(s);
    CHECK_EQ(st["sam"]["contract"], "sam");
    CHECK_EQ(st["sam"]["candidates"].size(), size_t(3));
    CHECK_EQ(st["sam"]["chosen"].get<int>(), 1);
    CHECK_EQ(st["sam"]["box"][0].get<double>(), 10.0);
    CHECK_EQ(st["sam"]["clicks"].get<int>(), 1);
    // Esc twice: clear, then leave.
    s.sam_clear();
    CHECK_EQ(s.sam_steps().size(), size_t(0));
    CHECK(!s.editing());
}

TEST(brush_and_eraser_edit_the_mask_and_saving_sends_it) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    s.open(8);  // spoon_handle, 900 x 600, no prediction
    settle(s);
    s.set_tool(tool::brush);
    CHECK(s.editing());
    CHECK_EQ(s.edit_area(), 0);
    s.brush_radius() = 2;
    s.brush_begin({100, 100});
    s.brush_end();
    CHECK_EQ(s.edit_area(), 13);  // x^2 + y^2 <= 4: 1 + 4 + 4 + 4 pixels
    s.brush_begin({200, 100});
    s.brush_move({210, 100});
    s.brush_end();
    // The capsule of radius 2 around (200..210, 100): rows 100 (198..212), 99/101 (199..211), 98/102
    // (200..210): 15 + 2 * 13 + 2 * 11.
    CHECK_EQ(s.edit_area(), 13 + 63);
    CHECK_EQ(s.edit_area(), aff::mask_area(s.edit_mask().view()));
    s.set_tool(tool::eraser);
    CHECK(s.editing());
    s.brush_begin({100, 100});
    s.brush_end();
    CHECK_EQ(s.edit_area(), 63);
    CHECK(s.brush_undo());
    CHECK_EQ(s.edit_area(), 76);
    CHECK_EQ(s.edit_source(), "brush");
    settle(s);
    CHECK(h.uploads.count(s.edit_texture()) == 1);
    CHECK(s.save_fix());
    settle(s);
    CHECK_EQ(h.journal.size(), size_t(1));
    if (h.journal.empty()) return;
    CHECK_EQ(h.journal[0]["mask_source"], "brush");
    CHECK_EQ(h.journal[0]["item"].get<int>(), -1);
    auto m = aff::rle_parse_json(h.journal[0]["mask"].dump());
    CHECK(m && m->width == 900 && m->height == 600 && aff::rle_area(*m) == 76);
    CHECK_EQ(state(s)["current"]["mask_area"].get<int>(), 76);  // the sample's fix is the shown mask
    CHECK(s.status_of(8) == aff::review_status::fixed);
    // Undo removes the fix.
    CHECK(s.undo());
    settle(s);
    CHECK_EQ(state(s)["current"]["mask_area"].get<int>(), 0);
}

TEST(frame_statistics_over_the_last_120_frames) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    s.frame_tick();
    for (int i = 0; i < 130; ++i) {  // 10 frames that fall out of the window, then 100 x 10, 19 x 20, 1 x 100
        h.clock_ms += i < 10 ? 500 : i < 110 ? 10 : i < 129 ? 20 : 100;
        s.frame_tick();
    }
    const auto f = s.frame_times();
    CHECK_EQ(f.count, size_t(120));
    CHECK_NEAR(f.mean, (1000.0 + 380.0 + 100.0) / 120.0, 1e-9);
    CHECK_EQ(f.p95, 20.0);
    CHECK_EQ(f.max, 100.0);
    CHECK_EQ(f.last, 100.0);
}

TEST(state_json_has_every_documented_field) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    json st = state(s);
    for (const char* k : {"ready", "samples", "filtered", "decided", "error", "current", "view", "tool", "sam", "journal",
                          "overlay", "frame_ms", "help"})
        CHECK(st.contains(k));
    for (const char* k : {"index", "id", "status", "sample_verdict", "selection", "items", "mask_area", "has_gt", "iou"})
        CHECK(st["current"].contains(k));
    for (const char* k : {"verdict", "note", "fixed"}) CHECK(st["current"]["items"][0].contains(k));
    for (const char* k : {"image_screen", "image_size", "zoom"}) CHECK(st["view"].contains(k));
    for (const char* k : {"available", "reason", "clicks", "busy", "candidates", "chosen", "edit_area", "last_error",
                          "decode_ms"})
        CHECK(st["sam"].contains(k));
    for (const char* k : {"last_seq", "pending", "failed"}) CHECK(st["journal"].contains(k));
    for (const char* k : {"pred", "gt", "diff", "opacity"}) CHECK(st["overlay"].contains(k));
    for (const char* k : {"last", "mean", "p95", "max", "count"}) CHECK(st["frame_ms"].contains(k));
    CHECK_EQ(st["tool"], "view");
    CHECK_EQ(st["current"]["status"], "undecided");
    CHECK_EQ(st["current"]["sample_verdict"], "none");
    CHECK_EQ(st["view"]["image_size"][0].get<int>(), 640);
}

TEST(view_fit_zoom_and_pan_map_image_to_screen) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    s.set_canvas(100, 50, 800, 400);  // 640 x 480 fits by height: zoom 400 / 480
    const auto& v = s.view();
    CHECK_NEAR(v.zoom, 400.0 / 480.0, 1e-12);
    json st = state(s);
    CHECK_NEAR(st["view"]["image_screen"][1].get<double>(), 50.0, 1e-9);
    CHECK_NEAR(st["view"]["image_screen"][3].get<double>(), 450.0, 1e-9);
    CHECK_NEAR(st["view"]["image_screen"][0].get<double>(), 100 + (800 - 640 * 400.0 / 480) / 2, 1e-9);
    const aff::point under = v.to_image({300, 200});
    s.zoom_at(2, {300, 200});
    const aff::point after = s.view().to_image({300, 200});
    CHECK_NEAR(after.x, under.x, 1e-9);
    CHECK_NEAR(after.y, under.y, 1e-9);
    s.pan(10, -5);
    CHECK_NEAR(s.view().to_image({310, 195}).x, under.x, 1e-9);
    s.fit();
    CHECK_NEAR(s.view().zoom, 400.0 / 480.0, 1e-12);
}

TEST(export_shows_the_report) {
    fixture::host h(AFF_SAMPLE_DIR);
    session s(h, opts());
    settle(s);
    s.export_start("coco");
    CHECK(s.export_busy());
    settle(s);
    CHECK(!s.export_busy());
    CHECK(s.export_report().find("\"coco\"") != std::string::npos);
}

AFF_TEST_MAIN()
