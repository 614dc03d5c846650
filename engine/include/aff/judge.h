// judge.h - judging a predicted mask: the overlay a VLM judge looks at, its prompt, the verdict
// parser, the policy that turns verdicts into accept / reject / send-to-human, and the geometric
// judge used when no judge endpoint is configured.
//
//   aff::rgb_image ov = aff::judge_overlay_render(img, pred_mask, boxes, points).value();
//   std::string text = aff::judge_prompt_render({.instruction = s.instruction,
//                                                .reasoning = think_and_rethink,
//                                                .answer = answer_json});
//   // send judge_prompt_system() + the overlay (chat.h); then
//   aff::result<aff::judge_verdict> v = aff::judge_verdict_parse(reply, aff::judge_parse_mode::strict);
//   aff::judge_decision d = aff::judge_policy_apply(aff::judge_policy{}, v.value());
//
//   // no endpoint: the geometric judge (its name, "geometric@1", goes into the output)
//   aff::geometric_judgement g = aff::judge_geometric({.mask = m, .boxes = b, .points = p});
//
// Coordinates: the overlay, the boxes and the points of the geometric judge are ORIGINAL pixels
// (the mask's space; map answers back first, geometry.h). Boxes are inclusive.
// Verdict JSON (judge-vlm@1): {"verdict": "accept"|"reject"|"unsure", "score": 0..10, "reason": "..."}.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/mask.h"
#include "aff/status.h"

namespace aff {

// ---- Overlay -------------------------------------------------------------------------------------

struct overlay_style {
    rgb8 tint{255, 0, 255};     // mask fill colour (magenta: rare in household scenes)
    double alpha = 0.45;        // fill opacity 0..1: out = (1 - alpha) * pixel + alpha * tint
    rgb8 contour{255, 255, 0};  // mask outline (yellow)
    int contour_width = 0;      // px; 0 = max(1, round(min(W, H) / 320))
    rgb8 box{0, 255, 0};        // answer boxes (green), outline only
    int line_width = 0;         // px; 0 = as contour_width
    rgb8 point{255, 0, 0};      // answer points (red discs with a white ring)
    int point_radius = 0;       // px; 0 = max(3, round(min(W, H) / 100))
};

// The image with the mask tinted, its contour (foreground pixels with a 4-neighbour on the
// background or the image border, thickened inward to contour_width), the boxes and the points drawn
// in that order. Errors: mask size != image size (size_mismatch), empty image (invalid_argument).
// Boxes and points partly outside the image are clipped; an empty mask draws no tint.
result<rgb_image> judge_overlay_render(const rgb_image& img, mask_view m, const std::vector<box>& boxes,
                                       const std::vector<point>& points, const overlay_style& style = {});

// ---- VLM judge prompt ----------------------------------------------------------------------------

inline constexpr const char* judge_prompt_key = "judge-vlm@1";  // recorded in every judge line

struct judge_prompt_input {
    std::string instruction;               // the sample's instruction (as the user wrote it)
    std::string reasoning;                 // the reasoner's <think> (+ <rethink>) text; "" -> "(none)"
    std::string answer;                    // the answer items as JSON text (original pixels); "" -> "(none)"
    std::string object, part, affordance;  // optional hints; lines omitted when empty
};

std::string_view judge_prompt_system();  // the system message of judge-vlm@1
// The user text of judge-vlm@1 (goes after the overlay image). Deterministic: same input, same bytes.
std::string judge_prompt_render(const judge_prompt_input& in);

// ---- Verdict -------------------------------------------------------------------------------------

enum class verdict_kind { accept, reject, unsure };
const char* verdict_kind_name(verdict_kind v);  // "accept" | "reject" | "unsure"

enum class judge_parse_mode {
    strict,   // the whole reply (surrounding whitespace allowed) is exactly one JSON object with exactly
              // the keys verdict (one of the three strings, lower case), score (a number in [0, 10],
              // not a bool or string) and reason (a string); anything else is an error
    lenient,  // the first balanced {...} in the reply (after a ```json fence if there is one, else
              // anywhere in prose) is parsed; verdict case-insensitive (also "accepted", "rejected",
              // "uncertain"); score may be a numeric string or "7/10"; reason optional; other keys
              // ignored. Range and set checks stay.
};
const char* judge_parse_mode_name(judge_parse_mode m);  // "strict" | "lenient"

struct judge_verdict {
    verdict_kind verdict = verdict_kind::unsure;
    double score = 0;  // 0..10
    std::string reason;
    judge_parse_mode mode = judge_parse_mode::strict;  // how it was read
    bool extracted = false;  // lenient: the object was cut out of a larger text (fence or prose)
    size_t offset = 0;       // byte offset of the object in the reply
};

// Errors: parse_error (no object / bad JSON; column = byte offset in the reply), missing_field,
// wrong_type (field "verdict" / "score" / "reason"), invalid_argument (a verdict outside the set, a
// score outside [0, 10] or not finite), unsupported (strict: an unexpected key).
result<judge_verdict> judge_verdict_parse(std::string_view reply,
                                          judge_parse_mode mode = judge_parse_mode::strict);
// Strict first, then lenient when strict fails; the result says which mode succeeded. On failure
// the error is the lenient one.
result<judge_verdict> judge_verdict_parse_any(std::string_view reply);

// {"verdict":"accept","score":8,"reason":"..."} (compact, stable key order)
std::string judge_verdict_json(const judge_verdict& v);

// ---- Policy --------------------------------------------------------------------------------------

enum class judge_decision { accept, reject, human };
const char* judge_decision_name(judge_decision d);  // "accept" | "reject" | "human"

// threshold@1: accept when verdict == accept AND score >= accept_min_score; otherwise reject when
// verdict == reject OR score <= reject_max_score; otherwise send to a human.
struct judge_policy {
    double accept_min_score = 7.0;
    double reject_max_score = 3.0;
};
inline constexpr const char* judge_policy_key = "threshold@1";
// Fails (invalid_argument) unless 0 <= reject_max_score < accept_min_score <= 10.
status judge_policy_check(const judge_policy& p);
judge_decision judge_policy_apply(const judge_policy& p, const judge_verdict& v);
// "threshold@1 accept>=7 reject<=3" (recorded in the run summary)
std::string judge_policy_describe(const judge_policy& p);

// ---- Geometric judge -----------------------------------------------------------------------------

inline constexpr const char* judge_geometric_key = "geometric@1";  // the judge's name in outputs

struct geometric_judge_config {
    double min_points_inside = 1.0;     // fraction of answer points on the mask foreground
    double min_box_iou = 0.5;           // IoU (inclusive) of the mask's tight box with the answer boxes' hull
    double min_mask_in_boxes = 0.8;     // fraction of mask pixels inside at least one answer box
    double min_area_fraction = 0.0005;  // mask area / image area, lower bound
    double max_area_fraction = 0.6;     // ... upper bound
    double min_reward_fraction = 0.5;   // reward_total / reward_max, when a reward is given
};

struct geometric_judge_input {
    mask_view mask;                      // the predicted mask (union of the items' masks), original pixels
    std::vector<box> boxes;              // answer boxes, original pixels
    std::vector<point> points;           // answer points, original pixels
    std::optional<double> reward_total;  // e.g. reward_breakdown::total, when GT exists
    double reward_max = 10.0;            // the reward profile's maximum
};

struct judge_check {
    std::string name;        // "points_inside" | "box_iou" | "mask_in_boxes" | "area" | "reward"
    bool applicable = true;  // false: not evaluated (no points, no boxes, no reward) -- not counted
    bool passed = false;
    double value = 0;    // the measured quantity
    std::string detail;  // "1/2 points on the mask", "IoU 0.31 < 0.5", ...
};

struct geometric_judgement {
    judge_verdict verdict;            // mode strict, extracted false
    std::vector<judge_check> checks;  // always the five, in the order above
};

// score = 10 * passed / applicable (one decimal); verdict: accept when every applicable check passes,
// reject when the mask is empty, no check is applicable, or two or more fail, unsure when one fails.
// reason: "geometric judge (geometric@1): all 4 checks passed" or "... failed: box_iou (IoU 0.31 <
// 0.5); area (...)". With the default policy: all pass -> accept, one of four fails (7.5) -> human.
geometric_judgement judge_geometric(const geometric_judge_input& in, const geometric_judge_config& cfg = {});

}  // namespace aff
