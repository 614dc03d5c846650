// Tests of reward.h: the Affordance-R1 reward in its three profiles, term by term, and the assignment
// solver behind its accuracy term.
//
// Expected values are hand arithmetic (written out next to each case) on the facts of
// docs/reference/affordance-r1.md sections 4-6 (the published verl/utils/reward_score/aff_r1.py,
// commit d040e27) and on docs/reward.md (the default profile's fixes, the vision-reasoner profile).
// Facts of Python itself (re.fullmatch with DOTALL, str.split/strip, json.loads, float accumulation)
// were confirmed with small snippets in /usr/bin/python3; nothing here comes from running our code.
//
// The reference profile is checked for EXACT equality of every term and of the total: the total is
// expected as the left-to-right sum think + answer + accuracy + non_repeat + affordance + box_num.
//
// The real model outputs are read from AFF_FIXTURES_DIR/affordance-r1-outputs (set by
// tests/engine/CMakeLists.txt; -sNODERAWFS=1 under wasm).
#include "aff/reward.h"

#include <cstdint>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "aff/similarity.h"
#include "check.h"
#include "test_util.h"

#ifndef AFF_FIXTURES_DIR
#define AFF_FIXTURES_DIR "tests/fixtures"  // only for a bare -fsyntax-only check; CMake sets the real path
#endif

namespace {

using aff::reward_breakdown;
using aff::reward_profile;

const reward_profile kRef = reward_profile::reference;
const reward_profile kDef = reward_profile::default_profile;
const reward_profile kVR = reward_profile::vision_reasoner;

// ---- building responses and solutions ------------------------------------------------------------

std::string nums(std::initializer_list<int> v) {
    std::string s = "[";
    bool first = true;
    for (int x : v) {
        if (!first) s += ", ";
        s += std::to_string(x);
        first = false;
    }
    return s + "]";
}

// A predicted answer item {"bbox_2d": [...], "point_2d": [...], "affordance": aff}.
std::string pred(int x1, int y1, int x2, int y2, int px, int py, const std::string& aff = "hold") {
    return "{\"bbox_2d\": " + nums({x1, y1, x2, y2}) + ", \"point_2d\": " + nums({px, py}) + ", \"affordance\": \"" + aff + "\"}";
}
// A predicted item without the affordance key (the vision-reasoner shape).
std::string pred_vr(int x1, int y1, int x2, int y2, int px, int py) {
    return "{\"bbox_2d\": " + nums({x1, y1, x2, y2}) + ", \"point_2d\": " + nums({px, py}) + "}";
}
// A GT item of the EasyR1 solution string.
std::string gt(int x1, int y1, int x2, int y2, int px, int py) { return pred_vr(x1, y1, x2, y2, px, py); }

std::string list(std::initializer_list<std::string> items) {
    std::string s = "[";
    bool first = true;
    for (const std::string& it : items) {
        if (!first) s += ", ";
        s += it;
        first = false;
    }
    return s + "]";
}

// A well-formed Affordance-R1 response around `answer`. The reasoning text has no '.', so the whole
// response is one "sentence" for non_repeat (no repeats: non_repeat 1) unless the answer adds dots.
const std::string kHead =
    "<think>The knife has a handle and a blade</think>\n<rethink>The handle is the part to hold</rethink>\n<answer>";
std::string r1(const std::string& answer) { return kHead + answer + "</answer>"; }
// A well-formed VisionReasoner response (no rethink block).
std::string vr(const std::string& answer) { return "<think>The knife has a handle</think>\n<answer>" + answer + "</answer>"; }

reward_breakdown score(std::string_view response, std::string_view solution, std::string_view aff_name, reward_profile p,
                       const aff::word_similarity* sim = nullptr) {
    return aff::reward_score(response, solution, aff_name, p, aff::reward_config_for(p), sim);
}

// Exact check of the six terms and of the total (left-to-right sum of the expected terms).
#define CHECK_TERMS(r, t, a, acc, nr, af, bn)                                                              \
    do {                                                                                                   \
        const reward_breakdown& r_ = (r);                                                                  \
        CHECK_EQ(r_.think_format, double(t));                                                              \
        CHECK_EQ(r_.answer_format, double(a));                                                             \
        CHECK_EQ(r_.accuracy, double(acc));                                                                \
        CHECK_EQ(r_.non_repeat, double(nr));                                                               \
        CHECK_EQ(r_.affordance, double(af));                                                               \
        CHECK_EQ(r_.box_num, double(bn));                                                                  \
        CHECK_EQ(r_.total, double(t) + double(a) + double(acc) + double(nr) + double(af) + double(bn));    \
    } while (0)

// A test backend that knows only lower-case words ([a-z_]+): like the case-sensitive GoogleNews table,
// "Hold" and "cut with" are out of its vocabulary (nullopt). Similarities: a word with itself 1,
// hold~grasp 0.81 (passes > 0.8), hold~grip exactly 0.8 (fails, strict), anything else 0.1.
class lower_vocab_similarity final : public aff::word_similarity {
public:
    std::optional<double> similarity(std::string_view a, std::string_view b) const override {
        if (!contains(a) || !contains(b)) return std::nullopt;
        if (a == b) return 1.0;
        auto is = [&](std::string_view x, std::string_view y) { return (a == x && b == y) || (a == y && b == x); };
        if (is("hold", "grasp")) return 0.81;
        if (is("hold", "grip")) return 0.8;
        return 0.1;
    }
    bool contains(std::string_view w) const override {
        if (w.empty()) return false;
        for (char c : w)
            if (!((c >= 'a' && c <= 'z') || c == '_')) return false;
        return true;
    }
    const char* name() const override { return "test-lower"; }
};

// Python's left-to-right accumulation of answer_format (per item: += item_score / item_count), the
// order aff_r1.py sums in (a key that raises "stops the count", keeping the partial sum).
double accumulate(const std::vector<double>& item_scores) {
    double s = 0.0;
    const double n = double(item_scores.size());
    for (double v : item_scores) s += v / n;
    return s;
}

// Worked example of affordance-r1.md section 4.
const std::string kWorkedPred = pred(105, 105, 205, 205, 160, 160, "hold");
const std::string kWorkedGT = gt(100, 100, 200, 200, 150, 150);
const std::string kFarGT = gt(600, 600, 700, 700, 650, 650);

}  // namespace

// ---- profiles and config ------------------------------------------------------------------------

TEST(reward_profile_names_and_configs) {
    CHECK_EQ(std::string(aff::reward_profile_name(kRef)), std::string("reference"));
    CHECK_EQ(std::string(aff::reward_profile_name(kDef)), std::string("default"));
    CHECK_EQ(std::string(aff::reward_profile_name(kVR)), std::string("vision-reasoner"));
    for (reward_profile p : {kRef, kDef, kVR}) {
        aff::result<reward_profile> back = aff::reward_profile_from_name(aff::reward_profile_name(p));
        REQUIRE(back.has_value());
        CHECK(*back == p);
    }
    CHECK(!aff::reward_profile_from_name("bogus").has_value());
    CHECK(!aff::reward_profile_from_name("").has_value());
    // Reference thresholds (affordance-r1.md section 4): IoU > 0.65, L1 < 10, distance < 30, 0.8, 120.
    const aff::reward_config ref = aff::reward_config_for(kRef);
    CHECK_EQ(ref.iou_threshold, 0.65);
    CHECK_EQ(ref.l1_threshold, 10.0);
    CHECK_EQ(ref.point_threshold, 30.0);
    CHECK_EQ(ref.similarity_threshold, 0.8);
    CHECK_EQ(ref.max_items, 120);
    CHECK_EQ(aff::reward_config_for(kDef).iou_threshold, 0.65);  // docs/reward.md: "the same numbers"
    CHECK_EQ(aff::reward_config_for(kVR).iou_threshold, 0.5);    // VisionReasoner: IoU > 0.5
}

// ---- the worked example --------------------------------------------------------------------------

TEST(reward_reference_worked_example_accuracy) {
    // pred [105,105,205,205] vs GT [100,100,200,200], inclusive:
    //   inter = (200-105+1)^2 = 96^2 = 9216; each area = 101^2 = 10201; union = 20402-9216 = 11186;
    //   IoU = 9216/11186 = 0.8239 > 0.65 -> 1
    //   L1 = mean(5,5,5,5) = 5 < 10 -> 1
    //   distance = sqrt(10^2+10^2) = 14.14 < 30, and (160,160) lies in [105,205]^2 -> 1
    // accuracy = 3 / max(1,1) = 3.0
    const reward_breakdown one = score(r1(list({kWorkedPred})), list({kWorkedGT}), "hold", kRef);
    CHECK_EQ(one.accuracy, 3.0);
    // Against two GT items (the second far away): 3 / max(1,2) = 1.5; box_num 1 != 2 -> 0.
    const reward_breakdown two = score(r1(list({kWorkedPred})), list({kWorkedGT, kFarGT}), "hold", kRef);
    CHECK_EQ(two.accuracy, 1.5);
    CHECK_EQ(two.box_num, 0.0);
    // Two identical GT items: still only one can be matched, 1.5.
    CHECK_EQ(score(r1(list({kWorkedPred})), list({kWorkedGT, kWorkedGT}), "hold", kRef).accuracy, 1.5);
    // The default profile computes the same accuracy.
    CHECK_EQ(score(r1(list({kWorkedPred})), list({kWorkedGT}), "hold", kDef).accuracy, 3.0);
    CHECK_EQ(score(r1(list({kWorkedPred})), list({kWorkedGT, kFarGT}), "hold", kDef).accuracy, 1.5);
}

TEST(reward_reference_worked_example_totals_10) {
    // think 1 (fullmatch) + answer 3 (1 item: 4-list, 2-list, affordance key) + accuracy 3 +
    // non_repeat 1 (no '.' at all) + affordance 1 (one item, "hold" == "hold") + box_num 1 (1 == 1) = 10
    const std::string resp = r1(list({kWorkedPred}));
    const std::string sol = list({kWorkedGT});
    const reward_breakdown a = score(resp, sol, "hold", kRef, nullptr);
    CHECK_TERMS(a, 1, 3, 3, 1, 1, 1);
    CHECK_EQ(a.total, 10.0);
    CHECK_EQ(std::string(a.similarity), std::string("exact"));
    CHECK_EQ(a.predicted_items, 1);
    CHECK_EQ(a.gt_items, 1);
    const aff::exact_similarity exact;
    const reward_breakdown b = score(resp, sol, "hold", kRef, &exact);
    CHECK_TERMS(b, 1, 3, 3, 1, 1, 1);
    CHECK_EQ(std::string(b.similarity), std::string("exact"));
    // Another GT affordance: exact 0 -> total 9.
    CHECK_TERMS(score(resp, sol, "cut", kRef, &exact), 1, 3, 3, 1, 0, 1);
    // Default profile: the same 10.
    CHECK_TERMS(score(resp, sol, "hold", kDef, &exact), 1, 3, 3, 1, 1, 1);
    // vision-reasoner on an Affordance-R1 response: the <rethink> block breaks its fullmatch
    // (<think>.*?</think>\s*<answer>: only one </think>, followed by <rethink>) -> think 0; answer_format
    // counts bbox_2d + point_2d only -> 2; accuracy 3 (IoU 0.824 > 0.5); non_repeat 1; no affordance or
    // box_num term -> 0 + 2 + 3 + 1 = 6.
    CHECK_TERMS(score(resp, sol, "hold", kVR, &exact), 0, 2, 3, 1, 0, 0);
}

// ---- quirk 1: the affordance term ---------------------------------------------------------------

TEST(reward_reference_quirk1_multi_item_affordance_is_zero) {
    // Two predicted items, each equal to one of two GT items, both affordances "hold" == aff_name.
    // gensim gets a list of two words -> an array -> `> 0.8` raises -> 0.
    //   answer 3/2 + 3/2 = 3; accuracy (3+3)/2 = 3; box_num 2 == 2 -> 1
    // total 1 + 3 + 3 + 1 + 0 + 1 = 9.
    const std::string resp = r1(list({pred(100, 100, 199, 199, 150, 150, "hold"), pred(300, 300, 399, 399, 350, 350, "hold")}));
    const std::string sol = list({gt(100, 100, 199, 199, 150, 150), gt(300, 300, 399, 399, 350, 350)});
    const aff::exact_similarity exact;
    CHECK_TERMS(score(resp, sol, "hold", kRef, nullptr), 1, 3, 3, 1, 0, 1);
    CHECK_TERMS(score(resp, sol, "hold", kRef, &exact), 1, 3, 3, 1, 0, 1);
    const lower_vocab_similarity lower;
    CHECK_TERMS(score(resp, sol, "hold", kRef, &lower), 1, 3, 3, 1, 0, 1);
    // One item: a plain comparison, 1.
    CHECK_EQ(score(r1(list({kWorkedPred})), list({kWorkedGT}), "hold", kRef, &lower).affordance, 1.0);
    // One item without the affordance key: item['affordance'] raises -> 0 (answer 2: no key).
    const reward_breakdown nokey = score(r1(list({pred_vr(105, 105, 205, 205, 160, 160)})), list({kWorkedGT}), "hold", kRef);
    CHECK_TERMS(nokey, 1, 2, 3, 1, 0, 1);
}

TEST(reward_reference_quirk1_case_vocabulary_and_threshold) {
    const lower_vocab_similarity lower;
    const std::string sol = list({kWorkedGT});
    auto with = [&](const std::string& aff) { return r1(list({pred(105, 105, 205, 205, 160, 160, aff)})); };
    // "Hold": out of the (case-sensitive) vocabulary -> 0; total 1+3+3+1+0+1 = 9.
    const reward_breakdown cap = score(with("Hold"), sol, "hold", kRef, &lower);
    CHECK_TERMS(cap, 1, 3, 3, 1, 0, 1);
    CHECK_EQ(std::string(cap.similarity), std::string("test-lower"));
    // Multi-word with a space: out of vocabulary -> 0, even against the "_" form.
    CHECK_EQ(score(with("cut with"), sol, "cut_with", kRef, &lower).affordance, 0.0);
    CHECK_EQ(score(with("cut_with"), sol, "cut_with", kRef, &lower).affordance, 1.0);
    // No normalisation in the reference, exact match either: "Hold" != "hold".
    CHECK_EQ(score(with("Hold"), sol, "hold", kRef, nullptr).affordance, 0.0);
    // Threshold strict: 0.81 > 0.8 -> 1; exactly 0.8 -> 0; 0.1 -> 0.
    CHECK_EQ(score(with("grasp"), sol, "hold", kRef, &lower).affordance, 1.0);
    CHECK_EQ(score(with("grip"), sol, "hold", kRef, &lower).affordance, 0.0);
    CHECK_EQ(score(with("cut"), sol, "hold", kRef, &lower).affordance, 0.0);
    // The GT side out of vocabulary: 0.
    CHECK_EQ(score(with("hold"), sol, "Hold", kRef, &lower).affordance, 0.0);
}

// ---- quirk 3: swallowed errors ------------------------------------------------------------------

TEST(reward_reference_quirk3_unparseable_scores_non_repeat_only) {
    const std::string sol = list({kWorkedGT});
    // No tags at all: every term raises or fails except non_repeat, which starts at 1.
    // ("I think the handle" has no '.', one sentence, no repeat.)
    const reward_breakdown none = score("I think the handle", sol, "hold", kRef);
    CHECK_TERMS(none, 0, 0, 0, 1, 0, 0);
    CHECK_EQ(none.total, 1.0);
    CHECK_EQ(none.predicted_items, -1);
    // Well-formed tags (the fullmatch only needs the tags) around broken JSON: think 1 + non_repeat 1.
    const reward_breakdown broken = score(r1("[{\"bbox_2d\": [105,105,205,205], \"point_2d\": [160,160]"), sol, "hold", kRef);
    CHECK_TERMS(broken, 1, 0, 0, 1, 0, 0);
    CHECK_EQ(broken.total, 2.0);
    CHECK_EQ(broken.predicted_items, -1);
    // json.loads rejects a trailing comma, single quotes, and text after the value (all confirmed in
    // Python): the same 2.
    CHECK_TERMS(score(r1("[" + kWorkedPred + ",]"), sol, "hold", kRef), 1, 0, 0, 1, 0, 0);
    CHECK_TERMS(score(r1("[{'bbox_2d': [105,105,205,205], 'point_2d': [160,160], 'affordance': 'hold'}]"), sol, "hold", kRef),
                1, 0, 0, 1, 0, 0);
    CHECK_TERMS(score(r1(list({kWorkedPred}) + " and that is all"), sol, "hold", kRef), 1, 0, 0, 1, 0, 0);
    // Whitespace around the JSON is eaten by the search's \s* (and json.loads allows it): normal 10.
    CHECK_TERMS(score(r1("\n  " + list({kWorkedPred}) + "  \n"), sol, "hold", kRef), 1, 3, 3, 1, 1, 1);
    // An unparseable solution: accuracy and box_num raise (0); answer_format, affordance do not read it.
    CHECK_TERMS(score(r1(list({kWorkedPred})), "not json", "hold", kRef), 1, 3, 0, 1, 1, 0);
    CHECK_EQ(score(r1(list({kWorkedPred})), "not json", "hold", kRef).gt_items, -1);
}

// ---- quirk 4: fullmatch ---------------------------------------------------------------------------

TEST(reward_reference_quirk4_fullmatch) {
    const std::string sol = list({kWorkedGT});
    const std::string ok = r1(list({kWorkedPred}));
    CHECK_TERMS(score(ok, sol, "hold", kRef), 1, 3, 3, 1, 1, 1);
    // Trailing space / newline, leading space, text before or after: think 0, everything else kept (9).
    CHECK_TERMS(score(ok + " ", sol, "hold", kRef), 0, 3, 3, 1, 1, 1);
    CHECK_TERMS(score(ok + "\n", sol, "hold", kRef), 0, 3, 3, 1, 1, 1);
    CHECK_TERMS(score(" " + ok, sol, "hold", kRef), 0, 3, 3, 1, 1, 1);
    CHECK_TERMS(score("Answer: " + ok, sol, "hold", kRef), 0, 3, 3, 1, 1, 1);
    CHECK_TERMS(score(ok + " done", sol, "hold", kRef), 0, 3, 3, 1, 1, 1);
    // Missing </think> or </rethink>: the literal tag is required -> 0.
    const std::string ans = "<answer>" + list({kWorkedPred}) + "</answer>";
    CHECK_TERMS(score("<think>a\n<rethink>b</rethink>\n" + ans, sol, "hold", kRef), 0, 3, 3, 1, 1, 1);
    CHECK_TERMS(score("<think>a</think>\n<rethink>b\n" + ans, sol, "hold", kRef), 0, 3, 3, 1, 1, 1);
    // Missing rethink block entirely: 0.
    CHECK_TERMS(score("<think>a</think>\n" + ans, sol, "hold", kRef), 0, 3, 3, 1, 1, 1);
    // Nothing between the tags, no whitespace: fine (.*? and \s* may be empty) -> 1.
    CHECK_EQ(score("<think></think><rethink></rethink>" + ans, sol, "hold", kRef).think_format, 1.0);
    // \s between blocks is Python's Unicode whitespace (confirmed: re.fullmatch accepts both):
    // U+3000 (UTF-8 E3 80 80) and U+001C (a str.isspace() character).
    CHECK_EQ(score("<think>a</think>\xE3\x80\x80<rethink>b</rethink>\x1c" + ans, sol, "hold", kRef).think_format, 1.0);
    CHECK_EQ(score("<think>a</think>\t\r\n\f\v<rethink>b</rethink>  " + ans, sol, "hold", kRef).think_format, 1.0);
    // Non-whitespace between blocks: 0.
    CHECK_EQ(score("<think>a</think>x<rethink>b</rethink>" + ans, sol, "hold", kRef).think_format, 0.0);
    // DOTALL: newlines inside blocks are fine.
    CHECK_EQ(score("<think>a\nb\n</think><rethink>\n</rethink>" + ans, sol, "hold", kRef).think_format, 1.0);
}

// ---- quirk 5: the first answer block, JSON shapes -------------------------------------------------

TEST(reward_reference_quirk5_first_answer_block) {
    const std::string sol = list({kWorkedGT});
    const std::string second = "<answer>" + list({kFarGT, kFarGT}) + "</answer>";
    // Two answer blocks, the first right: re.search's lazy group takes the first; the fullmatch still
    // succeeds (the last .*? absorbs "</answer><answer>..." - confirmed in Python) -> 10.
    CHECK_TERMS(score(r1(list({kWorkedPred})) + second, sol, "hold", kRef), 1, 3, 3, 1, 1, 1);
    CHECK_TERMS(score(r1(list({kWorkedPred})) + "\n" + second, sol, "hold", kRef), 1, 3, 3, 1, 1, 1);
    // The first broken, the second right: the first is used -> think 1 + non_repeat 1 = 2.
    CHECK_TERMS(score(r1("[{\"bbox_2d\":") + "<answer>" + list({kWorkedPred}) + "</answer>", sol, "hold", kRef),
                1, 0, 0, 1, 0, 0);
    // An unclosed first <answer>: the lazy group runs to the first </answer>, taking the second opening
    // tag with it ("[x<answer>[...]") -> not JSON -> 2.
    CHECK_TERMS(score(kHead + "[x<answer>" + list({kWorkedPred}) + "</answer>", sol, "hold", kRef), 1, 0, 0, 1, 0, 0);
    // Default: the blocks must appear once each -> think 0; the first answer is still the one scored.
    const reward_breakdown d = score(r1(list({kWorkedPred})) + second, sol, "hold", kDef);
    CHECK_EQ(d.think_format, 0.0);
    CHECK_EQ(d.accuracy, 3.0);
    CHECK_EQ(d.box_num, 1.0);
}

TEST(reward_reference_quirk5_json_object_answer) {
    const std::string gt1 = list({kWorkedGT});
    const std::string gt2 = list({kWorkedGT, kFarGT});
    // {"affordance": "hold"}: iterating a dict gives its keys. Key "affordance": 'bbox_2d' in it? no;
    // 'point_2d'? no; 'affordance'? yes -> +1; 1 key -> answer 1/1 = 1. box_num: len = 1 key == 1 GT -> 1.
    // accuracy: "affordance"['bbox_2d'] raises -> 0; affordance term: the same lookup raises -> 0.
    // total 1 + 1 + 0 + 1 + 0 + 1 = 4.
    CHECK_TERMS(score(r1("{\"affordance\": \"hold\"}"), gt1, "hold", kRef), 1, 1, 0, 1, 0, 1);
    // {"affordance": "hold", "bbox_2d": [...]}: first key +1 -> += 1/2; second key "bbox_2d" is a
    // substring of itself -> "bbox_2d"['bbox_2d'] raises and stops the count at 0.5. 2 keys == 2 GT.
    CHECK_TERMS(score(r1("{\"affordance\": \"hold\", \"bbox_2d\": [105,105,205,205]}"), gt2, "hold", kRef), 1, 0.5, 0, 1, 0, 1);
    // A full item as an object: the first key "bbox_2d" raises at once -> answer 0; 3 keys != 1 GT.
    const std::string obj = "{\"bbox_2d\": [105,105,205,205], \"point_2d\": [160,160], \"affordance\": \"hold\"}";
    CHECK_TERMS(score(r1(obj), gt1, "hold", kRef), 1, 0, 0, 1, 0, 0);
    // Substring semantics: "the_affordance" contains "affordance" -> +1/2; "x" -> +0. 2 keys == 2 GT.
    CHECK_TERMS(score(r1("{\"the_affordance\": 0, \"x\": 1}"), gt2, "hold", kRef), 1, 0.5, 0, 1, 0, 1);
    // A string answer: len() counts characters; its characters are the items (no key substring) ->
    // answer 0; "ab" has 2 characters == 2 GT -> box_num 1. total 1 + 0 + 0 + 1 + 0 + 1 = 3.
    CHECK_TERMS(score(r1("\"ab\""), gt2, "hold", kRef), 1, 0, 0, 1, 0, 1);
    // Python counts code points: "é" (UTF-8 C3 A9) and "\u00e9x" -> 1 and 2 characters.
    CHECK_EQ(score(r1("\"\xC3\xA9\""), gt1, "hold", kRef).box_num, 1.0);
    CHECK_EQ(score(r1("\"\\u00e9x\""), gt2, "hold", kRef).box_num, 1.0);
    // List items that are lists: membership. ["affordance"] -> +1 (answer 1), indexing raises for the
    // other terms; 1 item == 1 GT. total 4. ["bbox_2d"] -> the lookup raises -> answer 0; total 3.
    CHECK_TERMS(score(r1("[[\"affordance\"]]"), gt1, "hold", kRef), 1, 1, 0, 1, 0, 1);
    CHECK_TERMS(score(r1("[[\"bbox_2d\"]]"), gt1, "hold", kRef), 1, 0, 0, 1, 0, 1);
    // String items: substring. "an affordance" -> +1; "my bbox_2d" raises.
    CHECK_TERMS(score(r1("[\"an affordance\"]"), gt1, "hold", kRef), 1, 1, 0, 1, 0, 1);
    CHECK_TERMS(score(r1("[\"my bbox_2d\"]"), gt1, "hold", kRef), 1, 0, 0, 1, 0, 1);
    // A number as the answer: len(5) raises everywhere -> think 1 + non_repeat 1.
    CHECK_TERMS(score(r1("5"), gt1, "hold", kRef), 1, 0, 0, 1, 0, 0);
    // Default: an answer that is not a list scores 0 on every term.
    CHECK_TERMS(score(r1("{\"affordance\": \"hold\"}"), gt1, "hold", kDef), 0, 0, 0, 0, 0, 0);
    CHECK_TERMS(score(r1(obj), gt1, "hold", kDef), 0, 0, 0, 0, 0, 0);
    CHECK_TERMS(score(r1("\"ab\""), gt2, "hold", kDef), 0, 0, 0, 0, 0, 0);
    CHECK(!score(r1(obj), gt1, "hold", kDef).notes.empty());
}

TEST(reward_reference_quirk5_bad_item_zeroes_accuracy) {
    // pred: A (right) and B without point_2d; GT: A and B.
    //   answer_format: 3/2 + 2/2 = 2.5 (B has bbox + affordance)
    //   accuracy: [item['point_2d'] for item in data] raises KeyError -> 0
    //   affordance: two items -> 0; box_num 2 == 2 -> 1
    // total 1 + 2.5 + 0 + 1 + 0 + 1 = 5.5
    const std::string a = pred(100, 100, 199, 199, 150, 150, "hold");
    const std::string b_nopoint = "{\"bbox_2d\": [300,300,399,399], \"affordance\": \"hold\"}";
    const std::string sol = list({gt(100, 100, 199, 199, 150, 150), gt(300, 300, 399, 399, 350, 350)});
    CHECK_TERMS(score(r1(list({a, b_nopoint})), sol, "hold", kRef), 1, 2.5, 0, 1, 0, 1);
    // Without bbox_2d: the same (answer 3/2 + 2/2).
    const std::string b_nobox = "{\"point_2d\": [350,350], \"affordance\": \"hold\"}";
    CHECK_TERMS(score(r1(list({a, b_nobox})), sol, "hold", kRef), 1, 2.5, 0, 1, 0, 1);
    // A box of 3 numbers (single item): answer 0 + 1 + 1 = 2; numpy cannot split 3 columns in 4 -> 0.
    const std::string sol1 = list({kWorkedGT});
    CHECK_TERMS(score(r1("[{\"bbox_2d\": [105,105,205], \"point_2d\": [160,160], \"affordance\": \"hold\"}]"), sol1, "hold", kRef),
                1, 2, 0, 1, 1, 1);
    // A box of 4 strings: a list of 4 -> answer 3 in the reference; numpy arithmetic on strings raises -> 0.
    const std::string strbox = "[{\"bbox_2d\": [\"105\",\"105\",\"205\",\"205\"], \"point_2d\": [160,160], \"affordance\": \"hold\"}]";
    CHECK_TERMS(score(r1(strbox), sol1, "hold", kRef), 1, 3, 0, 1, 1, 1);
    // Default: values checked -> the string box does not count (answer 2) and the item is not matched.
    CHECK_TERMS(score(r1(strbox), sol1, "hold", kDef), 1, 2, 0, 1, 1, 1);
}

// ---- quirk 6: empty lists -------------------------------------------------------------------------

TEST(reward_reference_quirk6_empty_list) {
    // [] vs 1 GT: answer 0 (no items), accuracy 0 (numpy cannot split an empty array - IndexError,
    // confirmed), affordance 0 (gensim gets an empty list), box_num 0 != 1 -> total 1 + 1 = 2.
    CHECK_TERMS(score(r1("[]"), list({kWorkedGT}), "hold", kRef), 1, 0, 0, 1, 0, 0);
    // [] vs []: box_num 0 == 0 -> 1; accuracy still 0 -> total 3.
    CHECK_TERMS(score(r1("[]"), "[]", "hold", kRef), 1, 0, 0, 1, 0, 1);
    // One item vs an empty GT: the GT array cannot be split -> accuracy 0; box_num 0;
    // answer 3 and affordance 1 do not read the GT -> 1 + 3 + 0 + 1 + 1 + 0 = 6.
    CHECK_TERMS(score(r1(list({kWorkedPred})), "[]", "hold", kRef), 1, 3, 0, 1, 1, 0);
    // Default (docs/reward.md fix 6): an empty prediction earns nothing for accuracy, answer_format or
    // affordance; box_num compares the lengths.
    CHECK_TERMS(score(r1("[]"), list({kWorkedGT}), "hold", kDef), 1, 0, 0, 1, 0, 0);
    CHECK_TERMS(score(r1("[]"), "[]", "hold", kDef), 1, 0, 0, 1, 0, 1);
}

// ---- quirk 7: the IoU threshold and the 120-item cut ------------------------------------------------

TEST(reward_reference_quirk7_iou_threshold) {
    // Boxes 10 px high, shifted along x; IoU = (w - s) / (w + s) for inclusive width w, shift s.
    // A: w 100, s 25: inter 75*10 = 750, union 1000+1000-750 = 1250, IoU 0.6 -> fails 0.65, passes 0.5.
    //    L1 = (25+0+25+0)/4 = 12.5 -> 0; points (50,5) vs (60,5): 10 < 30, inside -> 1.
    const std::string solA = list({gt(25, 0, 124, 9, 60, 5)});
    const reward_breakdown a = score(r1(list({pred(0, 0, 99, 9, 50, 5)})), solA, "hold", kRef);
    CHECK_EQ(a.accuracy, 1.0);  // 0 + 0 + 1
    CHECK_TERMS(a, 1, 3, 1, 1, 1, 1);
    // B: w 170, s 30: inter 140*10 = 1400, union 3400-1400 = 2000, IoU 0.7 -> passes. L1 15 -> 0. -> 2.
    const std::string solB = list({gt(30, 0, 199, 9, 60, 5)});
    CHECK_EQ(score(r1(list({pred(0, 0, 169, 9, 50, 5)})), solB, "hold", kRef).accuracy, 2.0);
    // C: w 33, s 7: inter 26*10 = 260, union 660-260 = 400, IoU 0.65 exactly (26/40 == 0.65 in double,
    //    confirmed) -> fails (strict). L1 (7+0+7+0)/4 = 3.5 -> 1; points 10 apart -> 1. -> 2.
    const std::string solC = list({gt(7, 0, 39, 9, 20, 5)});
    CHECK_EQ(score(r1(list({pred(0, 0, 32, 9, 10, 5)})), solC, "hold", kRef).accuracy, 2.0);
    // The default profile uses the same 0.65.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 9, 50, 5)})), solA, "hold", kDef).accuracy, 1.0);
    CHECK_EQ(score(r1(list({pred(0, 0, 169, 9, 50, 5)})), solB, "hold", kDef).accuracy, 2.0);
    // A caller's config overrides the threshold: IoU 0.6 > 0.5 -> 2.
    aff::reward_config cfg = aff::reward_config_for(kRef);
    cfg.iou_threshold = 0.5;
    CHECK_EQ(aff::reward_score(r1(list({pred(0, 0, 99, 9, 50, 5)})), solA, "hold", kRef, cfg, nullptr).accuracy, 2.0);
}

TEST(reward_reference_quirk7_120_item_cut) {
    // 121 items: the first equals the GT (score 3), the 120 others far away (score 0).
    // After the cut M = 120, N = 1: accuracy = 3 / max(120, 1) = 3/120 = 0.025 (not 3/121).
    // answer_format: 121 items of 3, accumulated 3/121 at a time = 3.000000000000003 (Python, confirmed).
    // affordance: 121 items -> 0; box_num 121 != 1 -> 0.
    const std::string g = gt(100, 100, 199, 199, 150, 150);
    std::string answer = "[";
    answer += pred(100, 100, 199, 199, 150, 150);
    for (int i = 0; i < 120; ++i) answer += ", " + pred(700, 700, 709, 709, 705, 705);
    const std::string ans121 = answer + "]";
    const double af121 = accumulate(std::vector<double>(121, 3.0));
    CHECK_TERMS(score(r1(ans121), list({g}), "hold", kRef), 1, af121, 0.025, 1, 0, 0);
    CHECK_EQ(3.0 / 120, 0.025);
    // The 121st item without point_2d: the key lookups run over ALL items before the cut -> accuracy 0.
    // answer: 120 items of 3 and one of 2 (bbox + affordance), accumulated per item over 121.
    std::string answer120 = "[";
    answer120 += pred(100, 100, 199, 199, 150, 150);
    for (int i = 0; i < 119; ++i) answer120 += ", " + pred(700, 700, 709, 709, 705, 705);
    const std::string ans_bad_last = answer120 + ", {\"bbox_2d\": [700,700,709,709], \"affordance\": \"hold\"}]";
    std::vector<double> scores_bad(120, 3.0);
    scores_bad.push_back(2.0);
    CHECK_TERMS(score(r1(ans_bad_last), list({g}), "hold", kRef), 1, accumulate(scores_bad), 0, 1, 0, 0);
    // 120 items exactly: no cut, 3/120 as well; answer 3/120 accumulated 120 times.
    CHECK_TERMS(score(r1(answer120 + "]"), list({g}), "hold", kRef), 1, accumulate(std::vector<double>(120, 3.0)), 0.025, 1, 0, 0);
    // Default: the same cut (max_items 120) -> 0.025.
    CHECK_EQ(score(r1(ans121), list({g}), "hold", kDef).accuracy, 0.025);
}

TEST(reward_reference_python_json_and_regex_details) {
    const std::string sol1 = list({kWorkedGT});
    const std::string sol2 = list({kWorkedGT, kFarGT});
    // Duplicate keys: json.loads keeps the LAST value (confirmed). The first bbox is far off, the last
    // is the worked example's -> accuracy 3; total 10.
    CHECK_TERMS(score(r1("[{\"bbox_2d\": [0,0,1,1], \"point_2d\": [160,160], \"affordance\": \"hold\", "
                         "\"bbox_2d\": [105,105,205,205]}]"),
                      sol1, "hold", kRef),
                1, 3, 3, 1, 1, 1);
    // An object answer with a duplicate key has len() = unique keys: {"affordance", "affordance", "x"}
    // -> 2 keys == 2 GT -> box_num 1; answer: "affordance" +1 -> 1/2, "x" 0 -> 0.5.
    CHECK_TERMS(score(r1("{\"affordance\": 1, \"affordance\": 2, \"x\": 3}"), sol2, "hold", kRef), 1, 0.5, 0, 1, 0, 1);
    // A non-object item after a good one: answer_format += 3/2, then 'bbox_2d' in 5 raises -> stops at
    // 1.5; accuracy and affordance raise on 5['...'] -> 0; box_num 2 == 2. total 1 + 1.5 + 0 + 1 + 0 + 1.
    CHECK_TERMS(score(r1("[" + kWorkedPred + ", 5]"), sol2, "hold", kRef), 1, 1.5, 0, 1, 0, 1);
    // The same with the number first: the count stops at once -> 0.
    CHECK_TERMS(score(r1("[5, " + kWorkedPred + "]"), sol2, "hold", kRef), 1, 0, 0, 1, 0, 1);
    // The answer search's \s* is Unicode-aware: U+001C before and U+3000 after the JSON are cut off
    // by the regex (group '[...]', confirmed), although json.loads alone would reject U+3000 -> 10.
    CHECK_TERMS(score(kHead + "\x1c" + list({kWorkedPred}) + "\xE3\x80\x80</answer>", sol1, "hold", kRef), 1, 3, 3, 1, 1, 1);
}

TEST(reward_reference_nan_and_infinity_boxes) {
    // json.loads accepts NaN / Infinity / -Infinity (affordance-r1.md: the parser follows it), and numpy
    // propagates them (confirmed: np.maximum(nan, 100) is nan, nan comparisons are False).
    const std::string sol = list({kWorkedGT});
    // [NaN,105,205,205]: a list of 4 -> answer 3. IoU NaN -> 0; L1 NaN -> 0; distance 14.1 but
    // 160 >= NaN is False (point not in its box) -> 0. accuracy 0; total 1 + 3 + 0 + 1 + 1 + 1 = 7.
    CHECK_TERMS(score(r1("[{\"bbox_2d\": [NaN,105,205,205], \"point_2d\": [160,160], \"affordance\": \"hold\"}]"), sol, "hold", kRef),
                1, 3, 0, 1, 1, 1);
    // [-Infinity,-Infinity,Infinity,Infinity]: inter = (200-100+1)^2 = 10201, area inf, union inf ->
    // IoU 0 -> 0; L1 inf -> 0; distance 14.1 and -inf <= 160 <= inf -> 1. accuracy 1; total 8.
    CHECK_TERMS(score(r1("[{\"bbox_2d\": [-Infinity,-Infinity,Infinity,Infinity], \"point_2d\": [160,160], \"affordance\": \"hold\"}]"),
                      sol, "hold", kRef),
                1, 3, 1, 1, 1, 1);
}

TEST(reward_weights_scale_the_total_only) {
    // reward_config weights multiply each term in the total; the breakdown keeps the raw terms.
    // Worked example terms 1, 3, 3, 1, 1, 1 with w_think 0, w_accuracy 2, w_box_num 0.5:
    // 0*1 + 1*3 + 2*3 + 1*1 + 1*1 + 0.5*1 = 11.5.
    aff::reward_config cfg = aff::reward_config_for(kRef);
    cfg.w_think_format = 0;
    cfg.w_accuracy = 2;
    cfg.w_box_num = 0.5;
    const reward_breakdown r = aff::reward_score(r1(list({kWorkedPred})), list({kWorkedGT}), "hold", kRef, cfg, nullptr);
    CHECK_EQ(r.think_format, 1.0);
    CHECK_EQ(r.accuracy, 3.0);
    CHECK_EQ(r.box_num, 1.0);
    CHECK_EQ(r.total, 11.5);
}

// ---- non_repeat -----------------------------------------------------------------------------------

TEST(reward_non_repeat) {
    const std::string sol = list({kWorkedGT});
    const std::string rest = "</think>\n<rethink>The handle</rethink>\n<answer>" + list({kWorkedPred}) + "</answer>";
    // Sentences (split on '.', stripped, empties dropped):
    //   "<think>Look", "It is a mug", "It is a mug" (repeat 1), "</think>...": 1 repeat -> 1; total 10.
    CHECK_TERMS(score("<think>Look. It is a mug. It is a mug." + rest, sol, "hold", kRef), 1, 3, 3, 1, 1, 1);
    // Three copies: the third is the second repeat -> 0; total 9.
    CHECK_TERMS(score("<think>Look. It is a mug. It is a mug. It is a mug." + rest, sol, "hold", kRef), 1, 3, 3, 0, 1, 1);
    // Two different sentences repeated once each: repeats reach 2 -> 0.
    CHECK_EQ(score("<think>Look. A mug. A cup. A mug. A cup." + rest, sol, "hold", kRef).non_repeat, 0.0);
    // "<think>It is a mug" differs from "It is a mug": only one real repeat -> 1.
    CHECK_EQ(score("<think>It is a mug. It is a mug." + rest, sol, "hold", kRef).non_repeat, 1.0);
    // Stripping is Python's str.strip(): spaces, newlines, U+3000 and U+001C go; empty pieces ("..") are
    // dropped and are not sentences: "A mug", "A mug" (1), "\u3000A mug\x1c" -> "A mug" (2) -> 0.
    CHECK_EQ(score("<think>Look. A mug ..  A mug. \xE3\x80\x80" "A mug\x1c." + rest, sol, "hold", kRef).non_repeat, 0.0);
    // Case matters: "A mug" and "a mug" differ -> 1.
    CHECK_EQ(score("<think>Look. A mug. a mug." + rest, sol, "hold", kRef).non_repeat, 1.0);
    // Plain strings outside the format: "x. x. x" -> 0; "x. x" -> 1 (and the total is non_repeat only).
    CHECK_TERMS(score("x. x. x", sol, "hold", kRef), 0, 0, 0, 0, 0, 0);
    CHECK_TERMS(score("x. x", sol, "hold", kRef), 0, 0, 0, 1, 0, 0);
    // The default and vision-reasoner profiles count the same way.
    CHECK_EQ(score("<think>Look. It is a mug. It is a mug. It is a mug." + rest, sol, "hold", kDef).non_repeat, 0.0);
    CHECK_EQ(score("<think>Look. It is a mug. It is a mug." + rest, sol, "hold", kDef).non_repeat, 1.0);
    CHECK_EQ(score("<think>Look. It is a mug. It is a mug. It is a mug." + rest, sol, "hold", kVR).non_repeat, 0.0);
}

// ---- the point rule and the strict thresholds -------------------------------------------------------

TEST(reward_point_in_own_box_and_strict_thresholds) {
    // Pred box [0,0,99,99] (inclusive 100x100) in all cases.
    // Point (100,50), just right of the box; GT the same box and point: IoU 1 -> 1, L1 0 -> 1,
    // distance 0 but the point is outside its own box -> 0. accuracy 2.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 100, 50)})), list({gt(0, 0, 99, 99, 100, 50)}), "hold", kRef).accuracy, 2.0);
    // On the corners (inclusive): (99,99) and (0,0) -> 3.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 99, 99)})), list({gt(0, 0, 99, 99, 99, 99)}), "hold", kRef).accuracy, 3.0);
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 0, 0)})), list({gt(0, 0, 99, 99, 0, 0)}), "hold", kRef).accuracy, 3.0);
    // Above the box (y = -1): 2.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 50, -1)})), list({gt(0, 0, 99, 99, 50, -1)}), "hold", kRef).accuracy, 2.0);
    // The rule is the PREDICTED point in the PREDICTED box: a point outside the prediction but inside
    // the GT box still fails. Pred [0,0,99,99] point (105,50); GT [10,0,109,99] point (105,50):
    // IoU 90*100/(20000-9000) = 0.818 -> 1; L1 (10+0+10+0)/4 = 5 -> 1; distance 0 but outside -> 0. -> 2.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 105, 50)})), list({gt(10, 0, 109, 99, 105, 50)}), "hold", kRef).accuracy, 2.0);
    // L1 exactly 10 fails: GT [20,0,119,99]: L1 (20+0+20+0)/4 = 10 -> 0;
    //   IoU 80*100/(20000-8000) = 0.667 -> 1; points (50,50)/(60,50): 10 -> 1. accuracy 2.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 50, 50)})), list({gt(20, 0, 119, 99, 60, 50)}), "hold", kRef).accuracy, 2.0);
    // L1 9.5 passes: GT [19,0,118,99]: IoU 81*100/(20000-8100) = 0.681 -> 1. accuracy 3.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 50, 50)})), list({gt(19, 0, 118, 99, 60, 50)}), "hold", kRef).accuracy, 3.0);
    // Distance exactly 30 fails: (50,50)/(68,74): sqrt(18^2 + 24^2) = sqrt(900) = 30 -> 0. accuracy 2.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 50, 50)})), list({gt(0, 0, 99, 99, 68, 74)}), "hold", kRef).accuracy, 2.0);
    // sqrt(17^2 + 24^2) = sqrt(865) = 29.41 passes -> 3.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 50, 50)})), list({gt(0, 0, 99, 99, 67, 74)}), "hold", kRef).accuracy, 3.0);
    // The same rules in the default profile.
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 100, 50)})), list({gt(0, 0, 99, 99, 100, 50)}), "hold", kDef).accuracy, 2.0);
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 50, 50)})), list({gt(20, 0, 119, 99, 60, 50)}), "hold", kDef).accuracy, 2.0);
    CHECK_EQ(score(r1(list({pred(0, 0, 99, 99, 50, 50)})), list({gt(0, 0, 99, 99, 68, 74)}), "hold", kDef).accuracy, 2.0);
}

// ---- Hungarian --------------------------------------------------------------------------------------

namespace {
// GT / prediction items whose pairwise scores (iou + l1 + point) are, for P = {P1, P2} and
// G = {G1, G2, G3}:
//        G1  G2  G3
//   P1    3   2   0
//   P2    2   0   0
// P1 = G1 = box [100,100,199,199], point (150,150).
// G2 = box [120,100,219,199], point (170,150). P2 = box [80,100,179,199], point (130,150).
// G3 = box [500,500,599,599], point (550,550) (far from everything).
//   P1-G2: IoU 80*100/(20000-8000) = 0.667 -> 1; L1 (20+0+20+0)/4 = 10 -> 0 (strict); dist 20 -> 1: 2
//   P2-G1: the same with the shift reversed: 2
//   P2-G2: inter 60*100 = 6000, IoU 6000/14000 = 0.43 -> 0; L1 20 -> 0; dist 40 -> 0: 0
// Every point lies inside its own box, so the scores are symmetric in the roles.
// Greedy (either order, or best pair first) takes P1-G1 (3) and is left with 0: 3. Optimal: P1-G2 +
// P2-G1 = 4.
const std::string kP1 = pred(100, 100, 199, 199, 150, 150);
const std::string kP2 = pred(80, 100, 179, 199, 130, 150);
const std::string kG1 = gt(100, 100, 199, 199, 150, 150);
const std::string kG2 = gt(120, 100, 219, 199, 170, 150);
const std::string kG3 = gt(500, 500, 599, 599, 550, 550);
}  // namespace

TEST(reward_hungarian_2x3_beats_greedy) {
    // 2 predictions, 3 GT: accuracy = (2 + 2) / max(2, 3) = 4/3 (greedy would give 3/3 = 1).
    // answer 3/2 + 3/2 = 3; affordance 0 (two items); box_num 2 != 3 -> 0. total 1 + 3 + 4/3 + 1.
    const std::string sol = list({kG1, kG2, kG3});
    CHECK_TERMS(score(r1(list({kP1, kP2})), sol, "hold", kRef), 1, 3, 4.0 / 3.0, 1, 0, 0);
    // The GT order does not matter.
    CHECK_EQ(score(r1(list({kP1, kP2})), list({kG3, kG2, kG1}), "hold", kRef).accuracy, 4.0 / 3.0);
    CHECK_EQ(score(r1(list({kP2, kP1})), list({kG2, kG3, kG1}), "hold", kRef).accuracy, 4.0 / 3.0);
    CHECK_EQ(score(r1(list({kP1, kP2})), sol, "hold", kDef).accuracy, 4.0 / 3.0);
    // vision-reasoner (IoU > 0.5 changes nothing here: 0.667 passes both, 0.43 fails both).
    CHECK_EQ(score(vr(list({kP1, kP2})), sol, "hold", kVR).accuracy, 4.0 / 3.0);
}

TEST(reward_hungarian_3x2_beats_greedy) {
    // The roles swapped: predictions G1, G2, G3 (as items with "hold"), GT P1, P2. Scores transposed:
    //        P1  P2
    //   G1    3   2
    //   G2    2   0
    //   G3    0   0
    // Optimal G1-P2 + G2-P1 = 4, / max(3, 2) = 4/3. answer 3 x (3/3) = 1+1+1 = 3.
    const std::string preds = list({pred(100, 100, 199, 199, 150, 150), pred(120, 100, 219, 199, 170, 150),
                                    pred(500, 500, 599, 599, 550, 550)});
    const std::string sol = list({gt(100, 100, 199, 199, 150, 150), gt(80, 100, 179, 199, 130, 150)});
    CHECK_TERMS(score(r1(preds), sol, "hold", kRef), 1, 3, 4.0 / 3.0, 1, 0, 0);
    CHECK_EQ(score(r1(preds), sol, "hold", kDef).accuracy, 4.0 / 3.0);
}

namespace {
// Brute force: the minimum over all injective maps of the smaller side into the larger.
double brute_min(const std::vector<double>& c, int rows, int cols) {
    const bool t = rows > cols;
    const int r = t ? cols : rows, k = t ? rows : cols;
    auto at = [&](int i, int j) { return t ? c[size_t(j) * size_t(cols) + size_t(i)] : c[size_t(i) * size_t(cols) + size_t(j)]; };
    double best = 1e300;
    std::vector<int> used(size_t(k), 0);
    std::function<void(int, double)> go = [&](int i, double acc) {
        if (i == r) {
            if (acc < best) best = acc;
            return;
        }
        for (int j = 0; j < k; ++j) {
            if (used[size_t(j)]) continue;
            used[size_t(j)] = 1;
            go(i + 1, acc + at(i, j));
            used[size_t(j)] = 0;
        }
    };
    go(0, 0.0);
    return best;
}
}  // namespace

TEST(assignment_min_cost_small_cases) {
    // 3x3: perms (0,1,2) 4+0+2 = 6, (0,2,1) 4+5+2 = 11, (1,0,2) 1+2+2 = 5, (1,2,0) 1+5+3 = 9,
    // (2,0,1) 3+2+2 = 7, (2,1,0) 3+0+3 = 6 -> 5 with rows -> cols 1, 0, 2.
    const double c3[] = {4, 1, 3, 2, 0, 5, 3, 2, 2};
    std::vector<int> m;
    CHECK_EQ(aff::assignment_min_cost(c3, 3, 3, &m), 5.0);
    REQUIRE(m.size() == 3);
    CHECK_EQ(m[0], 1);
    CHECK_EQ(m[1], 0);
    CHECK_EQ(m[2], 2);
    // The reward's cost matrix of the 2x3 case above: cost = 3 - score = [[0,1,3],[1,3,3]] -> 1 + 1 = 2
    // with P1 -> G2, P2 -> G1.
    const double c23[] = {0, 1, 3, 1, 3, 3};
    CHECK_EQ(aff::assignment_min_cost(c23, 2, 3, &m), 2.0);
    REQUIRE(m.size() == 2);
    CHECK_EQ(m[0], 1);
    CHECK_EQ(m[1], 0);
    // Its transpose, 3x2: [[0,1],[1,3],[3,3]] -> 2, rows 0 -> 1, 1 -> 0, 2 unmatched.
    const double c32[] = {0, 1, 1, 3, 3, 3};
    CHECK_EQ(aff::assignment_min_cost(c32, 3, 2, &m), 2.0);
    REQUIRE(m.size() == 3);
    CHECK_EQ(m[0], 1);
    CHECK_EQ(m[1], 0);
    CHECK_EQ(m[2], -1);
    // 1x1 and a single row.
    const double c11[] = {2.5};
    CHECK_EQ(aff::assignment_min_cost(c11, 1, 1), 2.5);
    const double c14[] = {3, 1, 2, 1.5};
    CHECK_EQ(aff::assignment_min_cost(c14, 1, 4, &m), 1.0);
    REQUIRE(m.size() == 1);
    CHECK_EQ(m[0], 1);
}

TEST(assignment_min_cost_random_vs_brute_force) {
    // Fixed-seed mt19937 (test_util.h: raw 32-bit outputs, same natively and as wasm). Costs are
    // multiples of 1/4 (exact in binary, so every sum is exact and the comparison can be ==), including
    // the reward's 0..3 integers and negative values.
    test_util::rng r(20260512u);
    int checked = 0;
    for (int trial = 0; trial < 400; ++trial) {
        const int rows = r.range(1, 6), cols = r.range(1, 6);
        const int kind = trial % 3;
        std::vector<double> c(size_t(rows) * cols);
        for (double& v : c) {
            if (kind == 0) v = double(r.range(0, 3));               // reward costs
            else if (kind == 1) v = double(r.range(0, 40)) / 4.0;    // 0 .. 10
            else v = double(r.range(-40, 40)) / 4.0;                 // -10 .. 10
        }
        std::vector<int> m;
        const double got = aff::assignment_min_cost(c.data(), rows, cols, &m);
        const double want = brute_min(c, rows, cols);
        CHECK_EQ(got, want);
        // The match: one entry per row, distinct columns, min(rows, cols) matched, summing to the cost.
        REQUIRE(m.size() == size_t(rows));
        std::vector<int> used(size_t(cols), 0);
        int matched = 0;
        double sum = 0;
        for (int i = 0; i < rows; ++i) {
            if (m[size_t(i)] < 0) continue;
            REQUIRE(m[size_t(i)] < cols);
            CHECK(!used[size_t(m[size_t(i)])]);
            used[size_t(m[size_t(i)])] = 1;
            ++matched;
            sum += c[size_t(i) * cols + size_t(m[size_t(i)])];
        }
        CHECK_EQ(matched, rows < cols ? rows : cols);
        CHECK_EQ(sum, want);
        ++checked;
    }
    CHECK_EQ(checked, 400);
}

// ---- default profile: the fixes ------------------------------------------------------------------

TEST(reward_label_normalise) {
    CHECK_EQ(aff::reward_label_normalise("hold"), std::string("hold"));
    CHECK_EQ(aff::reward_label_normalise("Hold"), std::string("hold"));
    CHECK_EQ(aff::reward_label_normalise("  Cut with "), std::string("cut_with"));
    CHECK_EQ(aff::reward_label_normalise("cut-With"), std::string("cut_with"));
    CHECK_EQ(aff::reward_label_normalise("cut_with"), std::string("cut_with"));
    CHECK_EQ(aff::reward_label_normalise(""), std::string(""));
}

TEST(reward_default_fix1_affordance_per_item_normalised) {
    const std::string two_sol = list({gt(100, 100, 199, 199, 150, 150), gt(300, 300, 399, 399, 350, 350)});
    auto two = [](const std::string& a, const std::string& b) {
        return r1(list({pred(100, 100, 199, 199, 150, 150, a), pred(300, 300, 399, 399, 350, 350, b)}));
    };
    const aff::exact_similarity exact;
    // Both "hold": mean(1, 1) = 1 -> total 1 + 3 + 3 + 1 + 1 + 1 = 10 (the reference gives 0 here).
    CHECK_TERMS(score(two("hold", "hold"), two_sol, "hold", kDef, &exact), 1, 3, 3, 1, 1, 1);
    // "hold" and "cut": mean(1, 0) = 0.5.
    CHECK_TERMS(score(two("hold", "cut"), two_sol, "hold", kDef, &exact), 1, 3, 3, 1, 0.5, 1);
    CHECK_EQ(score(two("hold", "cut"), two_sol, "hold", kDef, nullptr).affordance, 0.5);
    // Normalised labels: "Hold" -> "hold"; "Cut with" -> "cut_with" == "cut_with".
    CHECK_EQ(score(two("Hold", " hold"), two_sol, "hold", kDef, &exact).affordance, 1.0);
    CHECK_EQ(score(r1(list({pred(105, 105, 205, 205, 160, 160, "Cut with")})), list({kWorkedGT}), "cut_with", kDef, &exact).affordance,
             1.0);
    CHECK_EQ(score(r1(list({pred(105, 105, 205, 205, 160, 160, "cut-with")})), list({kWorkedGT}), "Cut with", kDef, &exact).affordance,
             1.0);
    // With the lower-case-only backend: the reference scores "Hold" 0, the default normalises first -> 1.
    const lower_vocab_similarity lower;
    const std::string one_hold_cap = r1(list({pred(105, 105, 205, 205, 160, 160, "Hold")}));
    CHECK_EQ(score(one_hold_cap, list({kWorkedGT}), "hold", kRef, &lower).affordance, 0.0);
    const reward_breakdown d = score(one_hold_cap, list({kWorkedGT}), "hold", kDef, &lower);
    CHECK_TERMS(d, 1, 3, 3, 1, 1, 1);
    CHECK_EQ(std::string(d.similarity), std::string("test-lower"));
    // Threshold still strict: grasp 0.81 -> 1, grip 0.8 -> 0; per item: mean(1, 0) = 0.5.
    CHECK_EQ(score(two("grasp", "grip"), two_sol, "hold", kDef, &lower).affordance, 0.5);
}

TEST(reward_default_fix3_unparseable_scores_zero) {
    const std::string sol = list({kWorkedGT});
    // No answer: 0 on every term (the reference gives non_repeat 1).
    const reward_breakdown none = score("I think the handle", sol, "hold", kDef);
    CHECK_TERMS(none, 0, 0, 0, 0, 0, 0);
    CHECK(!none.notes.empty());
    CHECK_EQ(none.predicted_items, -1);
    // Tags right, JSON broken: 0 (the reference gives 2).
    const reward_breakdown broken = score(r1("[{\"bbox_2d\": [105,105,205,205]"), sol, "hold", kDef);
    CHECK_TERMS(broken, 0, 0, 0, 0, 0, 0);
    CHECK(!broken.notes.empty());
    // Not a list: 0.
    CHECK_TERMS(score(r1("5"), sol, "hold", kDef), 0, 0, 0, 0, 0, 0);
}

TEST(reward_default_fix4_whitespace_allowed) {
    const std::string sol = list({kWorkedGT});
    const std::string ok = r1(list({kWorkedPred}));
    CHECK_TERMS(score(ok, sol, "hold", kDef), 1, 3, 3, 1, 1, 1);
    // Whitespace around: allowed (the reference scores think 0 for each of these).
    CHECK_TERMS(score(ok + " ", sol, "hold", kDef), 1, 3, 3, 1, 1, 1);
    CHECK_TERMS(score(ok + "\n\n", sol, "hold", kDef), 1, 3, 3, 1, 1, 1);
    CHECK_TERMS(score("\n " + ok, sol, "hold", kDef), 1, 3, 3, 1, 1, 1);
    CHECK_EQ(score(ok + " ", sol, "hold", kRef).think_format, 0.0);
    // Text before or after, a missing closing tag, blocks out of order, a block twice: 0.
    CHECK_EQ(score("Answer: " + ok, sol, "hold", kDef).think_format, 0.0);
    CHECK_EQ(score(ok + " done", sol, "hold", kDef).think_format, 0.0);
    const std::string ans = "<answer>" + list({kWorkedPred}) + "</answer>";
    CHECK_EQ(score("<think>a\n<rethink>b</rethink>\n" + ans, sol, "hold", kDef).think_format, 0.0);
    CHECK_EQ(score("<think>a</think>\n<rethink>b\n" + ans, sol, "hold", kDef).think_format, 0.0);
    CHECK_EQ(score("<rethink>b</rethink><think>a</think>" + ans, sol, "hold", kDef).think_format, 0.0);
    CHECK_EQ(score("<think>a</think><think>a</think><rethink>b</rethink>" + ans, sol, "hold", kDef).think_format, 0.0);
    // ...but the other terms survive a missing closing tag (the answer block is complete).
    CHECK_TERMS(score("<think>a\n<rethink>b</rethink>\n" + ans, sol, "hold", kDef), 0, 3, 3, 1, 1, 1);
}

TEST(reward_default_fix5_values_checked_bad_item_unmatched) {
    // pred: A (right) and B without point_2d; GT: A and B. The reference zeroes accuracy (5.5 total);
    // the default matches A: 3 / max(2, 2) = 1.5; answer (3 + 2) / 2 = 2.5; affordance mean(1, 1) = 1;
    // box_num 2 == 2. total 1 + 2.5 + 1.5 + 1 + 1 + 1 = 8.
    const std::string a = pred(100, 100, 199, 199, 150, 150, "hold");
    const std::string b_nopoint = "{\"bbox_2d\": [300,300,399,399], \"affordance\": \"hold\"}";
    const std::string sol = list({gt(100, 100, 199, 199, 150, 150), gt(300, 300, 399, 399, 350, 350)});
    const aff::exact_similarity exact;
    CHECK_TERMS(score(r1(list({a, b_nopoint})), sol, "hold", kDef, &exact), 1, 2.5, 1.5, 1, 1, 1);
    // Values: an empty affordance string, a number as affordance, a 3-number box, a 2-list of strings.
    // Reference answer_format counts keys / list lengths: 3 each for the first two.
    const std::string sol1 = list({kWorkedGT});
    const std::string empty_aff = "[{\"bbox_2d\": [105,105,205,205], \"point_2d\": [160,160], \"affordance\": \"\"}]";
    CHECK_EQ(score(r1(empty_aff), sol1, "hold", kRef).answer_format, 3.0);
    CHECK_EQ(score(r1(empty_aff), sol1, "hold", kDef).answer_format, 2.0);
    const std::string num_aff = "[{\"bbox_2d\": [105,105,205,205], \"point_2d\": [160,160], \"affordance\": 5}]";
    CHECK_EQ(score(r1(num_aff), sol1, "hold", kRef).answer_format, 3.0);
    CHECK_EQ(score(r1(num_aff), sol1, "hold", kDef).answer_format, 2.0);
    const std::string str_point = "[{\"bbox_2d\": [105,105,205,205], \"point_2d\": [\"a\",\"b\"], \"affordance\": \"hold\"}]";
    CHECK_EQ(score(r1(str_point), sol1, "hold", kRef).answer_format, 3.0);
    CHECK_EQ(score(r1(str_point), sol1, "hold", kRef).accuracy, 0.0);
    CHECK_EQ(score(r1(str_point), sol1, "hold", kDef).answer_format, 2.0);
    CHECK_EQ(score(r1(str_point), sol1, "hold", kDef).accuracy, 0.0);
    // Floats are numbers: [105.0, ...] is the worked example again -> 10 in both.
    const std::string floats = "[{\"bbox_2d\": [105.0,105,205,205e0], \"point_2d\": [160,160.0], \"affordance\": \"hold\"}]";
    CHECK_TERMS(score(r1(floats), sol1, "hold", kDef), 1, 3, 3, 1, 1, 1);
    // (The dots of "105.0" and "160.0" split the response into the sentences "...[105", "0,105,205,205e0]...[160,160",
    //  "0]...": no repeats, non_repeat 1.)
    CHECK_TERMS(score(r1(floats), sol1, "hold", kRef), 1, 3, 3, 1, 1, 1);
}

// ---- vision-reasoner --------------------------------------------------------------------------------

TEST(reward_vision_reasoner_profile) {
    const std::string sol = list({kWorkedGT});
    // <think></think><answer>: think 1 + answer 2 (bbox 4, point 2) + accuracy 3 + non_repeat 1 = 7.
    const reward_breakdown a = score(vr(list({pred_vr(105, 105, 205, 205, 160, 160)})), sol, "hold", kVR);
    CHECK_TERMS(a, 1, 2, 3, 1, 0, 0);
    CHECK_EQ(a.total, 7.0);
    // An affordance key changes nothing (answer still 2, no affordance term).
    CHECK_TERMS(score(vr(list({kWorkedPred})), sol, "hold", kVR), 1, 2, 3, 1, 0, 0);
    // IoU 0.6 passes (> 0.5): case A of the threshold test: 1 + 0 + 1 = 2.
    const std::string solA = list({gt(25, 0, 124, 9, 60, 5)});
    CHECK_EQ(score(vr(list({pred_vr(0, 0, 99, 9, 50, 5)})), solA, "hold", kVR).accuracy, 2.0);
    // IoU 0.65 (case C) passes too: 1 + 1 + 1 = 3.
    CHECK_EQ(score(vr(list({pred_vr(0, 0, 32, 9, 10, 5)})), list({gt(7, 0, 39, 9, 20, 5)}), "hold", kVR).accuracy, 3.0);
    // IoU exactly 0.5 fails: w 30, s 10: inter 20*10 = 200, union 600-200 = 400 -> 0.5.
    //   L1 (10+0+10+0)/4 = 5 -> 1; points (10,5)/(20,5) -> 1. accuracy 2.
    CHECK_EQ(score(vr(list({pred_vr(0, 0, 29, 9, 10, 5)})), list({gt(10, 0, 39, 9, 20, 5)}), "hold", kVR).accuracy, 2.0);
    // Trailing space: fullmatch fails -> think 0, 6.
    CHECK_TERMS(score(vr(list({pred_vr(105, 105, 205, 205, 160, 160)})) + " ", sol, "hold", kVR), 0, 2, 3, 1, 0, 0);
    // Unparseable: non_repeat only, 1.
    CHECK_TERMS(score("no answer", sol, "hold", kVR), 0, 0, 0, 1, 0, 0);
    // Two items, the accuracy over max(M, N) = 2: 3 / 2 = 1.5; answer 2/2 + 2/2 = 2.
    CHECK_TERMS(score(vr(list({pred_vr(105, 105, 205, 205, 160, 160), pred_vr(600, 0, 650, 50, 620, 20)})), sol, "hold", kVR),
                1, 2, 1.5, 1, 0, 0);
}

// ---- the six real outputs -------------------------------------------------------------------------

namespace {

struct real_output {
    const char* file;
    int box[4];
    int pt[2];
    const char* aff;
    int think_ref;  // extracted response: reference fullmatch
    int think_def;  // extracted response: default (complete, in order, once each)
    int acc_dy40;   // accuracy against the GT shifted down by 40 px
};

// From the files (ref: tests/fixtures/affordance-r1-outputs). Tags, by hand:
//   chair   <think>..</think> <rethink>..</rethink> <answer>..</answer>  question BEFORE -> extracted 1
//   hammer  all three closed                                            question AFTER  -> extracted 1
//   knife2  no </think>, no </rethink>                                               -> 0
//   knife3  no </think> ("...to hold\n\n<rethink>")                                 -> 0
//   mug     no </think>                                                               -> 0
//   mug1    no </rethink>                                                             -> 0
// non_repeat, by hand (split on '.'): chair 8 sentences, hammer 7, knife2 4, knife3 2, mug 3, mug1 4,
// all distinct ("be be", "side side", "its its", "hold hold" are doubled WORDS inside one sentence,
// not repeated sentences) -> 1 everywhere, raw or extracted.
// Shifted GT (+40 in y, box and point): same width, IoU = (h-40)/(h+40) for inclusive height h:
//   chair  h 192: 152/232 = 0.655 -> 1   hammer h 513: 473/553 = 0.855 -> 1
//   knife2 h 304: 264/344 = 0.767 -> 1   knife3 h 181: 141/221 = 0.638 -> 0
//   mug    h 449: 409/489 = 0.836 -> 1   mug1   h 281: 241/321 = 0.751 -> 1
//   L1 = (0+40+0+40)/4 = 20 -> 0; distance 40 -> 0. accuracy = the IoU bit.
// Shifted GT (+20 in x): IoU (w-20)/(w+20) with w = 431, 523, 341, 157, 241, 220 -> 0.911, 0.926,
//   0.889, 0.774, 0.847, 0.833 all > 0.65 -> 1; L1 (20+0+20+0)/4 = 10 -> 0 (strict); distance 20 and
//   the predicted point in its own box -> 1. accuracy 2 for all six.
// Own box/point as GT: IoU 1, L1 0, distance 0, point inside (checked: e.g. hammer (25,746) in
//   [0,274,522,786]) -> 3.
const real_output kReal[] = {
    {"chair.txt", {330, 319, 760, 510}, {480, 400}, "sit", 1, 1, 1},
    {"hammer.txt", {0, 274, 522, 786}, {25, 746}, "hold", 1, 1, 1},
    {"knife2.txt", {415, 3, 755, 306}, {664, 66}, "hold", 0, 0, 1},
    {"knife3.txt", {620, 19, 776, 199}, {731, 70}, "hold", 0, 0, 0},
    {"mug.txt", {570, 182, 810, 630}, {752, 314}, "grasp", 0, 0, 1},
    {"mug1.txt", {482, 266, 701, 546}, {656, 404}, "grasp", 0, 0, 1},
};

std::optional<std::string> read_fixture(const char* name) {
    const std::string path = std::string(AFF_FIXTURES_DIR) + "/affordance-r1-outputs/" + name;
    std::ifstream f(path, std::ios::binary);
    if (!f) return std::nullopt;
    std::ostringstream os;
    os << f.rdbuf();
    return os.str();
}

bool is_space(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r'; }

// The response part of a file: drop the question line (the first line, unless the text opens with
// <think>, in which case the last line), then trim surrounding whitespace (the files' layout).
// `trim` false keeps the blank lines between the response and the question.
std::string extract_response(const std::string& file_text, bool trim = true) {
    size_t b = 0;
    while (b < file_text.size() && is_space(file_text[b])) ++b;
    std::string r;
    if (file_text.compare(b, 7, "<think>") == 0) {
        r = file_text.substr(0, file_text.rfind('\n'));
    } else {
        r = file_text.substr(file_text.find('\n') + 1);
    }
    if (!trim) return r;
    size_t s = 0, e = r.size();
    while (s < e && is_space(r[s])) ++s;
    while (e > s && is_space(r[e - 1])) --e;
    return r.substr(s, e - s);
}

std::string own_gt(const real_output& o, int dx, int dy) {
    return list({gt(o.box[0] + dx, o.box[1] + dy, o.box[2] + dx, o.box[3] + dy, o.pt[0] + dx, o.pt[1] + dy)});
}

}  // namespace

TEST(reward_real_outputs_reference) {
    const aff::exact_similarity exact;
    for (const real_output& o : kReal) {
        std::printf("  %s\n", o.file);
        const std::optional<std::string> text = read_fixture(o.file);
        REQUIRE(text.has_value());
        const std::string resp = extract_response(*text);
        CHECK(resp.rfind("<think>", 0) == 0);
        // Own box/point: think as tabulated, answer 3, accuracy 3, non_repeat 1, affordance 1 (exact,
        // the file's own word), box_num 1 -> 10 for chair and hammer, 9 for the others.
        CHECK_TERMS(score(resp, own_gt(o, 0, 0), o.aff, kRef, &exact), o.think_ref, 3, 3, 1, 1, 1);
        CHECK_TERMS(score(resp, own_gt(o, 0, 0), o.aff, kRef, nullptr), o.think_ref, 3, 3, 1, 1, 1);
        // Shifted GTs.
        CHECK_TERMS(score(resp, own_gt(o, 0, 40), o.aff, kRef, &exact), o.think_ref, 3, o.acc_dy40, 1, 1, 1);
        CHECK_TERMS(score(resp, own_gt(o, 20, 0), o.aff, kRef, &exact), o.think_ref, 3, 2, 1, 1, 1);
        // Another GT affordance word: exact similarity 0.
        CHECK_EQ(score(resp, own_gt(o, 0, 0), "cut", kRef, &exact).affordance, 0.0);
        // The raw file, question included (before or after): the fullmatch fails -> think 0, total 9.
        CHECK_TERMS(score(*text, own_gt(o, 0, 0), o.aff, kRef, &exact), 0, 3, 3, 1, 1, 1);
        // vision-reasoner: the rethink block breaks its fullmatch -> 0 + 2 + 3 + 1 = 6.
        CHECK_TERMS(score(resp, own_gt(o, 0, 0), o.aff, kVR, &exact), 0, 2, 3, 1, 0, 0);
    }
}

TEST(reward_real_outputs_default) {
    const aff::exact_similarity exact;
    for (const real_output& o : kReal) {
        std::printf("  %s\n", o.file);
        const std::optional<std::string> text = read_fixture(o.file);
        REQUIRE(text.has_value());
        const std::string resp = extract_response(*text);
        CHECK_TERMS(score(resp, own_gt(o, 0, 0), o.aff, kDef, &exact), o.think_def, 3, 3, 1, 1, 1);
        CHECK_TERMS(score(resp, own_gt(o, 0, 40), o.aff, kDef, &exact), o.think_def, 3, o.acc_dy40, 1, 1, 1);
        CHECK_TERMS(score(resp, own_gt(o, 20, 0), o.aff, kDef, &exact), o.think_def, 3, 2, 1, 1, 1);
        // Raw file: the question is not whitespace -> think 0 in the default profile too.
        CHECK_TERMS(score(*text, own_gt(o, 0, 0), o.aff, kDef, &exact), 0, 3, 3, 1, 1, 1);
        // Capitalised GT label: the default normalises ("Sit" -> "sit"), the reference does not.
        std::string cap = o.aff;
        cap[0] = char(cap[0] - 'a' + 'A');
        CHECK_EQ(score(resp, own_gt(o, 0, 0), cap, kDef, &exact).affordance, 1.0);
        CHECK_EQ(score(resp, own_gt(o, 0, 0), cap, kRef, &exact).affordance, 0.0);
    }
}

TEST(reward_real_outputs_trailing_blank_lines) {
    // hammer's response keeps "</answer>\n\n" before its question when not trimmed: the reference's
    // fullmatch fails on the trailing newlines (think 0, total 9), the default allows them (10).
    const std::optional<std::string> text = read_fixture("hammer.txt");
    REQUIRE(text.has_value());
    const std::string untrimmed = extract_response(*text, false);
    CHECK(untrimmed.size() >= 2 && untrimmed.substr(untrimmed.size() - 2) == "\n\n");
    const aff::exact_similarity exact;
    const std::string sol = own_gt(kReal[1], 0, 0);
    CHECK_TERMS(score(untrimmed, sol, "hold", kRef, &exact), 0, 3, 3, 1, 1, 1);
    CHECK_TERMS(score(untrimmed, sol, "hold", kDef, &exact), 1, 3, 3, 1, 1, 1);
}

AFF_TEST_MAIN()
