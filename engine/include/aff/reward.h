// reward.h - the Affordance-R1 GRPO reward with a per-term breakdown, in three profiles.
//
// Terms (ref: docs/reference/affordance-r1.md section 4; Affordance-R1 verl/utils/reward_score/
// aff_r1.py). The total is a plain sum, at most 10 for the Affordance-R1 profiles and 7 for
// vision-reasoner:
//   think_format  0/1   the <think>/<rethink>/<answer> structure
//   answer_format 0..3  per item: +1 bbox_2d is a list of 4, +1 point_2d a list of 2, +1 "affordance"
//                       key; divided by the number of items
//   accuracy      0..3  optimal one-to-one matching (Hungarian, rectangular) of predicted and GT items
//                       on [IoU > t] + [mean |box diff| < 10] + [point distance < 30 and the point in its
//                       own box], summed over matched pairs and divided by max(M, N)
//   non_repeat    0/1   0 once two sentences (split on '.') have been seen before
//   affordance    0/1   similarity(predicted affordance, GT aff_name) > 0.8
//   box_num       0/1   number of predicted items == number of GT items
// Boxes use the inclusive "+1" pixel convention; all comparisons are strict; coordinates are the
// model's 840 space (as the training data).
//
// Profiles:
//  - reference: the published aff_r1.py bit for bit on realistic and malformed output, quirks
//    included (docs/reward.md lists each one and what we do not reproduce).
//  - default: the same terms with every quirk fixed (each fix documented next to the behaviour it
//    replaces in docs/reward.md).
//  - vision_reasoner: the parent VisionReasoner reward (think + answer, IoU > 0.5, max 7).
//
//   aff::reward_config cfg;                                   // reference values
//   aff::reward_breakdown r = aff::reward_score(text, solution_json, "hold",
//                                               aff::reward_profile::reference, cfg, &sim);
//   r.total, r.accuracy, ...
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "aff/response.h"
#include "aff/similarity.h"
#include "aff/status.h"

namespace aff {

enum class reward_profile { reference, default_profile, vision_reasoner };
const char* reward_profile_name(reward_profile p);  // "reference" | "default" | "vision-reasoner"
result<reward_profile> reward_profile_from_name(std::string_view name);

struct reward_config {
    double iou_threshold = 0.65;     // ref: aff_r1.py (the paper says 0.5); vision_reasoner uses 0.5
    double l1_threshold = 10.0;      // mean absolute box-coordinate difference, model-space pixels
    double point_threshold = 30.0;   // Euclidean point distance, model-space pixels
    double similarity_threshold = 0.8;
    int max_items = 120;             // both lists are cut to this many items
    // Weights of each term in the total (1 each in the reference).
    double w_think_format = 1, w_answer_format = 1, w_accuracy = 1, w_non_repeat = 1, w_affordance = 1, w_box_num = 1;
};

// The config a profile uses when the caller does not override it (vision_reasoner: IoU > 0.5).
reward_config reward_config_for(reward_profile p);

struct reward_breakdown {
    double think_format = 0, answer_format = 0, accuracy = 0, non_repeat = 0, affordance = 0, box_num = 0;
    double total = 0;
    int predicted_items = -1;  // -1: no parseable answer
    int gt_items = -1;         // -1: the solution string could not be parsed
    const char* similarity = "none";  // the backend used for the affordance term
    std::vector<std::string> notes;   // why terms scored what they did (default profile)
};

// predict: the raw response; solution: the EasyR1 JSON string of [{bbox_2d, point_2d}, ...];
// aff_name: the GT affordance label. `sim` may be null: the affordance term then uses exact match
// and says so.
reward_breakdown reward_score(std::string_view predict, std::string_view solution, std::string_view aff_name,
                              reward_profile profile, const reward_config& cfg, const word_similarity* sim);

// The default profile's label normalisation: trimmed, lower case, ' ' and '-' -> '_' ("Cut with" ->
// "cut_with", the form word2vec and WordNet use for multi-word labels).
std::string reward_label_normalise(std::string_view label);

// Optimal rectangular assignment (Hungarian / Jonker-Volgenant style shortest augmenting paths):
// the minimum total cost of matching min(rows, cols) pairs of a row-major rows x cols matrix.
// `match`, when given, receives for each row its column or -1.
double assignment_min_cost(const double* cost, int rows, int cols, std::vector<int>* match = nullptr);

}  // namespace aff
