// engine.judge: the overlay renderer on hand-built images, the judge prompt, the verdict parser
// (strict and lenient), the threshold policy, and the geometric judge on hand-built masks.
#include <string>

#include "aff/judge.h"
#include "check.h"

namespace {

aff::rgb_image grey(int w, int h, uint8_t v) {
    aff::rgb_image im;
    im.width = w;
    im.height = h;
    im.pixels.assign(size_t(w) * size_t(h) * 3, v);
    return im;
}
const uint8_t* px(const aff::rgb_image& im, int x, int y) {
    return im.pixels.data() + (size_t(y) * im.width + x) * 3;
}
bool is(const aff::rgb_image& im, int x, int y, int r, int g, int b) {
    const uint8_t* p = px(im, x, y);
    return p[0] == r && p[1] == g && p[2] == b;
}
aff::mask rect_mask(int w, int h, int x1, int y1, int x2, int y2) {  // inclusive
    aff::mask m(w, h);
    for (int y = y1; y <= y2; ++y)
        for (int x = x1; x <= x2; ++x) m.span().set(x, y, 1);
    return m;
}

}  // namespace

TEST(overlay_tint_contour_box_point) {
    aff::rgb_image im = grey(40, 40, 100);
    aff::mask m = rect_mask(40, 40, 10, 10, 19, 19);
    aff::overlay_style st;
    st.contour_width = 1;
    st.line_width = 1;
    st.point_radius = 1;
    auto r = aff::judge_overlay_render(im, m, {aff::box{25, 25, 35, 35}}, {aff::point{30, 5}}, st);
    CHECK(r.has_value());
    if (!r) return;
    const aff::rgb_image& o = r.value();
    // Interior: 0.55 * 100 + 0.45 * (255, 0, 255) = (169.75, 55, 169.75) -> (170, 55, 170).
    CHECK(is(o, 15, 15, 170, 55, 170));
    // Contour ring (foreground with a background 4-neighbour): yellow; the next ring in is tinted.
    CHECK(is(o, 10, 15, 255, 255, 0));
    CHECK(is(o, 19, 19, 255, 255, 0));
    CHECK(is(o, 11, 15, 170, 55, 170));
    // Background untouched.
    CHECK(is(o, 5, 30, 100, 100, 100));
    // Box outline green, its inside untouched.
    CHECK(is(o, 25, 30, 0, 255, 0));
    CHECK(is(o, 35, 35, 0, 255, 0));
    CHECK(is(o, 30, 30, 100, 100, 100));
    // Point: red centre, white ring (radius 1 + 1), grey beyond.
    CHECK(is(o, 30, 5, 255, 0, 0));
    CHECK(is(o, 32, 5, 255, 255, 255));
    CHECK(is(o, 34, 5, 100, 100, 100));
    // Input untouched.
    CHECK(is(im, 15, 15, 100, 100, 100));
}

TEST(overlay_contour_width_and_errors) {
    aff::rgb_image im = grey(30, 30, 0);
    aff::mask m = rect_mask(30, 30, 0, 0, 29, 9);  // touches the image border
    aff::overlay_style st;
    st.contour_width = 3;
    st.alpha = 1.0;
    auto r = aff::judge_overlay_render(im, m, {}, {}, st);
    CHECK(r.has_value());
    if (r) {
        CHECK(is(r.value(), 15, 0, 255, 255, 0));  // image border counts as outside
        CHECK(is(r.value(), 15, 2, 255, 255, 0));  // third ring
        CHECK(is(r.value(), 15, 3, 255, 0, 255));  // inside the rings: pure tint (alpha 1)
        CHECK(is(r.value(), 15, 7, 255, 255, 0));  // rings from the bottom edge (y = 9, 8, 7)
        CHECK(is(r.value(), 15, 6, 255, 0, 255));
        CHECK(is(r.value(), 15, 10, 0, 0, 0));
    }
    aff::mask small(10, 10);
    auto bad = aff::judge_overlay_render(im, small, {}, {});
    CHECK(!bad.has_value());
    if (!bad) CHECK(bad.error().code == aff::errc::size_mismatch);
    // Boxes and points outside the image are clipped, not errors.
    auto clip = aff::judge_overlay_render(im, m, {aff::box{-50, -50, 100, 100}}, {aff::point{-3, 500}});
    CHECK(clip.has_value());
}

TEST(judge_prompt_carries_the_inputs) {
    aff::judge_prompt_input in;
    in.instruction = "Where should I hold the mug?";
    in.reasoning = "The handle is made for grasping.";
    in.answer = R"([{"bbox_2d":[1,2,3,4],"point_2d":[2,3]}])";
    in.part = "handle";
    const std::string t = aff::judge_prompt_render(in);
    CHECK(t.find("Instruction: \"Where should I hold the mug?\"") != std::string::npos);
    CHECK(t.find("The handle is made for grasping.") != std::string::npos);
    CHECK(t.find(in.answer) != std::string::npos);
    CHECK(t.find("Expected part: handle\n") != std::string::npos);
    CHECK(t.find("Object:") == std::string::npos);  // empty hints are left out
    CHECK(t.find("\"verdict\"") != std::string::npos);
    CHECK_EQ(aff::judge_prompt_render(in), t);
    aff::judge_prompt_input empty;
    empty.instruction = "x";
    CHECK(aff::judge_prompt_render(empty).find("(none)") != std::string::npos);
    CHECK(!aff::judge_prompt_system().empty());
    CHECK_EQ(std::string(aff::judge_prompt_key), std::string("judge-vlm@1"));
}

TEST(verdict_strict) {
    using aff::judge_parse_mode;
    auto ok =
        aff::judge_verdict_parse("  {\"verdict\": \"accept\", \"score\": 8, \"reason\": \"right handle\"}\n");
    CHECK(ok.has_value());
    if (ok) {
        CHECK(ok->verdict == aff::verdict_kind::accept);
        CHECK_EQ(ok->score, 8.0);
        CHECK_EQ(ok->reason, std::string("right handle"));
        CHECK(ok->mode == judge_parse_mode::strict);
        CHECK(!ok->extracted);
    }
    auto fl = aff::judge_verdict_parse(R"({"verdict":"unsure","score":5.5,"reason":""})");
    CHECK(fl.has_value() && fl->score == 5.5 && fl->verdict == aff::verdict_kind::unsure);
    struct bad_case {
        const char* text;
        aff::errc code;
        const char* field;
    };
    const bad_case bad[] = {
        {"```json\n{\"verdict\":\"accept\",\"score\":8,\"reason\":\"x\"}\n```", aff::errc::parse_error, ""},
        {"Sure! {\"verdict\":\"accept\",\"score\":8,\"reason\":\"x\"}", aff::errc::parse_error, ""},
        {R"({"verdict":"accept","score":8,"reason":"x","confidence":0.9})", aff::errc::unsupported,
         "confidence"},
        {R"({"verdict":"Accept","score":8,"reason":"x"})", aff::errc::invalid_argument, "verdict"},
        {R"({"verdict":"maybe","score":8,"reason":"x"})", aff::errc::invalid_argument, "verdict"},
        {R"({"verdict":"accept","score":"8","reason":"x"})", aff::errc::wrong_type, "score"},
        {R"({"verdict":"accept","score":true,"reason":"x"})", aff::errc::wrong_type, "score"},
        {R"({"verdict":"accept","score":11,"reason":"x"})", aff::errc::invalid_argument, "score"},
        {R"({"verdict":"accept","score":-0.5,"reason":"x"})", aff::errc::invalid_argument, "score"},
        {R"({"verdict":"accept","score":8})", aff::errc::missing_field, "reason"},
        {R"({"verdict":"accept","score":8,"reason":3})", aff::errc::wrong_type, "reason"},
        {R"({"score":8,"reason":"x"})", aff::errc::missing_field, "verdict"},
        {R"([{"verdict":"accept","score":8,"reason":"x"}])", aff::errc::wrong_type, ""},
        {R"({"verdict":"accept","score":8,"reason":"x"} {"verdict":"reject"})", aff::errc::parse_error, ""},
        {"", aff::errc::parse_error, ""},
    };
    for (const bad_case& b : bad) {
        auto r = aff::judge_verdict_parse(b.text, judge_parse_mode::strict);
        CHECK(!r.has_value());
        if (!r) {
            CHECK_EQ(std::string(aff::errc_name(r.error().code)), std::string(aff::errc_name(b.code)));
            CHECK_EQ(r.error().field, std::string(b.field));
        }
    }
}

TEST(verdict_lenient) {
    using aff::judge_parse_mode;
    auto fenced = aff::judge_verdict_parse(
        "Here is my verdict:\n```json\n{\"verdict\": \"Reject\", \"score\": \"2/10\", \"reason\": \"blade, "
        "not "
        "handle {sic}\"}\n```\nThanks.",
        judge_parse_mode::lenient);
    CHECK(fenced.has_value());
    if (fenced) {
        CHECK(fenced->verdict == aff::verdict_kind::reject);
        CHECK_EQ(fenced->score, 2.0);
        CHECK_EQ(fenced->reason, std::string("blade, not handle {sic}"));
        CHECK(fenced->mode == judge_parse_mode::lenient);
        CHECK(fenced->extracted);
        CHECK_EQ(fenced->offset, size_t(28));
    }
    // Prose with an unrelated object first; extra keys ignored; reason optional.
    auto prose = aff::judge_verdict_parse(
        "The box {x} looks fine. {\"note\": 1} Final: "
        "{\"verdict\":\"accepted\",\"score\":9,\"confidence\":0.8}",
        judge_parse_mode::lenient);
    CHECK(prose.has_value());
    if (prose) {
        CHECK(prose->verdict == aff::verdict_kind::accept);
        CHECK_EQ(prose->score, 9.0);
        CHECK_EQ(prose->reason, std::string(""));
    }
    // The plain object is not "extracted".
    auto plain =
        aff::judge_verdict_parse(R"({"verdict":"unsure","score":5,"reason":"r"})", judge_parse_mode::lenient);
    CHECK(plain.has_value() && !plain->extracted);
    // Range checks stay.
    auto range = aff::judge_verdict_parse("{\"verdict\":\"accept\",\"score\":12}", judge_parse_mode::lenient);
    CHECK(!range.has_value() && range.error().field == "score");
    auto none = aff::judge_verdict_parse("I cannot judge this image.", judge_parse_mode::lenient);
    CHECK(!none.has_value() && none.error().code == aff::errc::parse_error);
    // parse_any: strict first, lenient on failure; says which.
    auto a1 = aff::judge_verdict_parse_any(R"({"verdict":"reject","score":1,"reason":"r"})");
    CHECK(a1.has_value() && a1->mode == judge_parse_mode::strict);
    auto a2 = aff::judge_verdict_parse_any("ok: {\"verdict\":\"reject\",\"score\":1,\"reason\":\"r\"}");
    CHECK(a2.has_value() && a2->mode == judge_parse_mode::lenient);
    // JSON out, stable.
    CHECK_EQ(aff::judge_verdict_json(a1.value()),
             std::string(R"({"verdict":"reject","score":1,"reason":"r"})"));
}

TEST(policy_thresholds) {
    aff::judge_policy p;  // accept >= 7, reject <= 3
    auto v = [](aff::verdict_kind k, double s) {
        aff::judge_verdict x;
        x.verdict = k;
        x.score = s;
        return x;
    };
    using aff::judge_decision;
    using aff::verdict_kind;
    CHECK(aff::judge_policy_apply(p, v(verdict_kind::accept, 7.0)) == judge_decision::accept);
    CHECK(aff::judge_policy_apply(p, v(verdict_kind::accept, 6.9)) == judge_decision::human);
    CHECK(aff::judge_policy_apply(p, v(verdict_kind::accept, 3.0)) == judge_decision::reject);
    CHECK(aff::judge_policy_apply(p, v(verdict_kind::accept, 3.1)) == judge_decision::human);
    CHECK(aff::judge_policy_apply(p, v(verdict_kind::reject, 10.0)) == judge_decision::reject);
    CHECK(aff::judge_policy_apply(p, v(verdict_kind::unsure, 9.0)) == judge_decision::human);
    CHECK(aff::judge_policy_apply(p, v(verdict_kind::unsure, 2.0)) == judge_decision::reject);
    aff::judge_policy q;
    q.accept_min_score = 9;
    q.reject_max_score = 5;
    CHECK(aff::judge_policy_apply(q, v(verdict_kind::accept, 8.0)) == judge_decision::human);
    CHECK(aff::judge_policy_apply(q, v(verdict_kind::unsure, 5.0)) == judge_decision::reject);
    CHECK(aff::judge_policy_check(p).has_value());
    aff::judge_policy bad;
    bad.accept_min_score = 3;
    bad.reject_max_score = 3;
    CHECK(!aff::judge_policy_check(bad).has_value());
    bad.accept_min_score = 11;
    CHECK(!aff::judge_policy_check(bad).has_value());
    CHECK_EQ(aff::judge_policy_describe(p), std::string("threshold@1 accept>=7 reject<=3"));
    CHECK_EQ(std::string(aff::judge_decision_name(judge_decision::human)), std::string("human"));
}

TEST(geometric_judge_on_hand_built_masks) {
    // 100 x 100 image, mask [20..39] x [30..49]: 400 px = 4% of the image; its tight box is exact.
    aff::mask m = rect_mask(100, 100, 20, 30, 39, 49);
    aff::geometric_judge_input in;
    in.mask = m.view();
    in.boxes = {aff::box{20, 30, 39, 49}};
    in.points = {aff::point{30, 40}};
    auto g = aff::judge_geometric(in);
    CHECK(g.verdict.verdict == aff::verdict_kind::accept);
    CHECK_EQ(g.verdict.score, 10.0);
    CHECK_EQ(g.checks.size(), size_t(5));
    CHECK(g.verdict.reason.find("geometric@1") != std::string::npos);
    CHECK(g.verdict.reason.find("all 4 checks passed") != std::string::npos);
    CHECK(!g.checks[4].applicable);  // no reward given
    CHECK_EQ(g.checks[1].value, 1.0);
    CHECK_EQ(g.checks[3].value, 0.04);

    // One point off the mask: 3 of 4 pass -> 7.5, unsure (-> human under the default policy).
    in.points = {aff::point{30, 40}, aff::point{80, 80}};
    g = aff::judge_geometric(in);
    CHECK(g.verdict.verdict == aff::verdict_kind::unsure);
    CHECK_EQ(g.verdict.score, 7.5);
    CHECK_EQ(g.checks[0].value, 0.5);
    CHECK(g.verdict.reason.find("points_inside") != std::string::npos);
    CHECK(aff::judge_policy_apply(aff::judge_policy{}, g.verdict) == aff::judge_decision::human);

    // Box [20..39] x [30..39] (half the mask): box IoU 200/400 = 0.5 passes, mask in box 50% fails.
    in.points = {aff::point{30, 35}};
    in.boxes = {aff::box{20, 30, 39, 39}};
    g = aff::judge_geometric(in);
    CHECK_EQ(g.checks[1].value, 0.5);
    CHECK(g.checks[1].passed);
    CHECK_EQ(g.checks[2].value, 0.5);
    CHECK(!g.checks[2].passed);
    CHECK(g.verdict.verdict == aff::verdict_kind::unsure);

    // A box far away: box_iou and mask_in_boxes fail -> reject; a low reward fails too.
    in.boxes = {aff::box{70, 70, 89, 89}};
    in.reward_total = 3.0;
    g = aff::judge_geometric(in);
    CHECK(g.verdict.verdict == aff::verdict_kind::reject);
    CHECK(g.checks[4].applicable && !g.checks[4].passed);
    CHECK_EQ(g.verdict.score, 4.0);  // 2 of 5 pass
    CHECK(aff::judge_policy_apply(aff::judge_policy{}, g.verdict) == aff::judge_decision::reject);

    // Two boxes whose hull is the mask's box; the reward passes at exactly half.
    in.boxes = {aff::box{20, 30, 29, 49}, aff::box{30, 30, 39, 49}};
    in.reward_total = 5.0;
    g = aff::judge_geometric(in);
    CHECK(g.verdict.verdict == aff::verdict_kind::accept);
    CHECK_EQ(g.checks[2].value, 1.0);

    // Area sanity: a full-image mask (100%) fails the upper bound.
    aff::mask full = rect_mask(100, 100, 0, 0, 99, 99);
    aff::geometric_judge_input big;
    big.mask = full.view();
    g = aff::judge_geometric(big);
    CHECK(!g.checks[3].passed);
    CHECK(g.verdict.verdict == aff::verdict_kind::unsure);  // the only applicable check fails
    CHECK_EQ(g.verdict.score, 0.0);

    // An empty mask: reject, score 0.
    aff::mask empty(100, 100);
    aff::geometric_judge_input e;
    e.mask = empty.view();
    e.points = {aff::point{1, 1}};
    g = aff::judge_geometric(e);
    CHECK(g.verdict.verdict == aff::verdict_kind::reject);
    CHECK_EQ(g.verdict.score, 0.0);
    CHECK(g.verdict.reason.find("empty") != std::string::npos);
}

AFF_TEST_MAIN()
