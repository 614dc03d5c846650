// engine.prompt: the versioned templates against the reference texts, question normalisation, the
// reasoner image plan (sizes, coords), Pillow-bilinear resizing on hand-computed vectors, encoding.
#include <string>

#include "aff/image.h"
#include "aff/prompt.h"
#include "check.h"

namespace {

// The reference texts, typed from the reference scripts (ref: hq-King/Affordance-R1
// evaluation_scripts/evaluation_aff_r1.py QUESTION_TEMPLATE; verl/utils/rl_dataset.py user_prompt,
// after "<image>\n"; JIA-Lab-research/VisionReasoner DETECTION_TEMPLATE), rendered for one question
// as Python's str.format would.
const char* const k_eval_knife =
    "Please answer \"where would you hold this knife\" with bboxs and points.Analyze the functional "
    "properties "
    "of specific parts of each object in the image and carefully find all the part(s) that matches the "
    "problem.Output the thinking process in <think> </think>, rethinking process in <rethink> </rethink> and "
    "final answer in <answer> </answer> tags.Output the bbox(es) and point(s) and affordance tpye(s) inside "
    "the interested object(s) in JSON format.i.e., <think> thinking process here </think><rethink> "
    "rethinking "
    "process here </rethink><answer>[{\"bbox_2d\": [10,100,200,210], \"point_2d\": [30,110], \"affordance\": "
    "\"hold\"}, {\"bbox_2d\": [225,296,706,786], \"point_2d\": [302,410], \"affordance\": "
    "\"grasp\"}]</answer>";

const char* const k_train_knife =
    "\nPlease answer \"where would you hold this knife?\" with bboxs and points.Analyze the functional "
    "properties of specific parts of each object in the image and carefully find all the part(s) that "
    "matches "
    "the problem.Output the thinking process in <think> </think>, rethinking process in <rethink> </rethink> "
    "and final answer in <answer> </answer> tags.Output the bbox(es) and point(s) and affordance tpye(s) "
    "inside the interested object(s) in JSON format.i.e., <think> thinking process here </think>,<rethink> "
    "rethinking process here </rethink>,<answer>[{\"bbox_2d\": [10,100,200,210], \"point_2d\": [30,110], "
    "\"affordance\": \"hold\"}, {\"bbox_2d\": [225,296,706,786], \"point_2d\": [302,410], \"affordance\": "
    "\"grasp\"}]</answer>";

const char* const k_vr_knife =
    "Please find \"where would you hold this knife\" with bboxs and points.Compare the difference between "
    "object(s) and find the most closely matched object(s).Output the thinking process in <think> </think> "
    "and "
    "final answer in <answer> </answer> tags.Output the bbox(es) and point(s) inside the interested "
    "object(s) "
    "in JSON format.i.e., <think> thinking process here </think><answer>[{\"bbox_2d\": [10,100,200,210], "
    "\"point_2d\": [30,110]}, {\"bbox_2d\": [225,296,706,786], \"point_2d\": [302,410]}]</answer>";

std::string render(const char* key, const std::string& instruction) {
    auto t = aff::prompt_find(key);
    CHECK(t.has_value());
    if (!t) return {};
    aff::prompt_vars v;
    v.instruction = instruction;
    auto r = aff::prompt_render(*t.value(), v);
    CHECK(r.has_value());
    return r ? r.value() : std::string();
}

aff::rgb_image solid(int w, int h, uint8_t r, uint8_t g, uint8_t b) {
    aff::rgb_image im;
    im.width = w;
    im.height = h;
    im.pixels.resize(size_t(w) * size_t(h) * 3);
    for (size_t i = 0; i < im.pixels.size(); i += 3)
        im.pixels[i] = r, im.pixels[i + 1] = g, im.pixels[i + 2] = b;
    return im;
}

}  // namespace

TEST(eval_prompt_is_the_reference_text_byte_for_byte) {
    // Trailing '?' and '.' stripped, upper case folded (evaluation: lower().strip(".\"?!")).
    CHECK_EQ(render("affordance-r1/eval@1", "Where would you hold this KNIFE?"), std::string(k_eval_knife));
    CHECK_EQ(render("affordance-r1/eval@1", "\"Where would you hold this knife.\""),
             std::string(k_eval_knife));
}

TEST(train_prompt_differs_by_two_commas_and_keeps_the_question_mark) {
    const std::string train = render("affordance-r1/train@1", "Where would you hold this knife?.");
    CHECK_EQ(train, std::string(k_train_knife));
    // The two templates differ exactly by the two commas (plus the training "\n" and the '?').
    std::string e = render("affordance-r1/eval@1", "Where would you hold this knife");
    std::string t = render("affordance-r1/train@1", "Where would you hold this knife");
    CHECK_EQ(t.size(), e.size() + 3);
    std::string t2 = t.substr(1);
    size_t a = t2.find("here </think>,"), b = t2.find("here </rethink>,<answer>");
    CHECK(a != std::string::npos && b != std::string::npos);
    if (a == std::string::npos || b == std::string::npos) return;
    t2.erase(b + 15, 1);
    t2.erase(a + 13, 1);
    CHECK_EQ(t2, e);
}

TEST(zero_shot_and_visionreasoner_templates) {
    CHECK_EQ(render("visionreasoner@1", "Where would you hold this knife?!"), std::string(k_vr_knife));
    // zero_shot.py: the evaluation text, but strip(".") only: the '?' of the AGD20K query stays.
    const std::string q = aff::prompt_agd20k_query("knife", "cut_with");
    CHECK_EQ(q, std::string("What part of the knife should we interact with in order to cut_with it?"));
    const std::string z = render("affordance-r1/zero-shot@1", q);
    CHECK(z.find("Please answer \"what part of the knife should we interact with in order to cut_with it?\" "
                 "with") == 0);
    CHECK(z.find("</think><rethink>") != std::string::npos);
}

TEST(registry_find_and_unknown_ids) {
    auto bare = aff::prompt_find("affordance-r1/eval");
    CHECK(bare.has_value());
    if (bare) CHECK_EQ(std::string(bare.value()->key), std::string("affordance-r1/eval@1"));
    auto bad = aff::prompt_find("affordance-r1/eval@7");
    CHECK(!bad.has_value());
    if (!bad) {
        CHECK(bad.error().code == aff::errc::unknown_id);
        for (const auto& t : aff::prompt_templates())
            CHECK(bad.error().message.find(std::string(t.key)) != std::string::npos);
    }
    // Keys are unique and each is id@version.
    const auto& all = aff::prompt_templates();
    CHECK(all.size() >= 6);
    for (size_t i = 0; i < all.size(); ++i) {
        CHECK_EQ(std::string(all[i].key), std::string(all[i].id) + "@" + std::to_string(all[i].version));
        for (size_t j = i + 1; j < all.size(); ++j) CHECK(all[i].key != all[j].key);
    }
    CHECK_EQ(std::string(aff::prompt_find("affordance-r1/train@1").value()->system),
             std::string("You are a helpful assistant."));
}

TEST(question_normalisation_is_python_lower_strip) {
    CHECK_EQ(aff::prompt_question("..Hello World..", "."), std::string("hello world"));
    CHECK_EQ(aff::prompt_question("\"Why?!\"", ".\"?!"), std::string("why"));
    CHECK_EQ(aff::prompt_question("a.b", "."), std::string("a.b"));
    CHECK_EQ(aff::prompt_question("???", ".\"?!"), std::string(""));
    CHECK_EQ(aff::prompt_question(" Keep spaces. ", "."), std::string(" keep spaces. "));
}

TEST(render_errors_name_the_missing_variable) {
    auto t = aff::prompt_find("affordance-r1/eval@1");
    aff::prompt_vars v;
    v.instruction = "  ";
    auto r = aff::prompt_render(*t.value(), v);
    CHECK(!r.has_value());
    if (!r) CHECK_EQ(r.error().field, std::string("instruction"));
    auto rw = aff::prompt_find("reasonaff-rewrite@1");
    CHECK(rw.has_value());
    aff::prompt_vars w;
    w.object = "mug";
    w.part = "handle";
    w.instruction = "Hold the mug by its handle.";
    auto r2 = aff::prompt_render(*rw.value(), w);
    CHECK(!r2.has_value());
    if (!r2) CHECK_EQ(r2.error().field, std::string("affordance"));
    w.affordance = "grasp";
    auto r3 = aff::prompt_render(*rw.value(), w);
    CHECK(r3.has_value());
    if (r3) {
        CHECK(r3->find("shows a mug") != std::string::npos);
        CHECK(r3->find("\"Hold the mug by its handle.\"") != std::string::npos);
        CHECK(r3->find("{\"instruction\": ") != std::string::npos);  // literal braces survive
        CHECK(r3->find("{Part}") == std::string::npos);
    }
}

TEST(image_plan_sizes_and_coords) {
    auto sq = aff::reasoner_image_plan_make({1920, 1080});
    CHECK(sq.has_value());
    CHECK(sq->sent == (aff::extent{840, 840}));
    CHECK_EQ(sq->coords, std::string("model840"));
    CHECK_EQ(sq->resize, std::string("squash"));

    aff::reasoner_image_options o;
    o.resize = aff::reasoner_resize::smart_resize;
    // Hand computation: round(480/28)=17 -> 476, round(640/28)=23 -> 644; 1080/28=38.6 -> 39*28=1092,
    // 1920/28=68.6 -> 69*28=1932; both pixel counts inside [3136, 12845056].
    auto a = aff::reasoner_image_plan_make({640, 480}, o);
    CHECK(a.has_value());
    CHECK(a->sent == (aff::extent{644, 476}));
    CHECK_EQ(a->coords, std::string("model644x476"));
    auto b = aff::reasoner_image_plan_make({1920, 1080}, o);
    CHECK(b->sent == (aff::extent{1932, 1092}));
    CHECK(b->answer_space == b->sent);
    auto c = aff::reasoner_image_plan_make({840, 840}, o);
    CHECK_EQ(c->coords, std::string("model840"));  // smart_resize leaves 840x840 alone

    o.resize = aff::reasoner_resize::none;
    auto n = aff::reasoner_image_plan_make({640, 480}, o);
    CHECK(n->sent == (aff::extent{640, 480}));
    CHECK(n->answer_space == (aff::extent{644, 476}));
    CHECK_EQ(n->coords, std::string("model644x476"));

    auto bad = aff::reasoner_image_plan_make({0, 480}, o);
    CHECK(!bad.has_value());
    o.resize = aff::reasoner_resize::smart_resize;
    auto thin = aff::reasoner_image_plan_make({5000, 20}, o);  // aspect ratio 250 > 200
    CHECK(!thin.has_value());

    auto e1 = aff::reasoner_coords_extent("model840");
    CHECK(e1.has_value() && e1.value() == (aff::extent{840, 840}));
    auto e2 = aff::reasoner_coords_extent("model644x476");
    CHECK(e2.has_value() && e2.value() == (aff::extent{644, 476}));
    CHECK(!aff::reasoner_coords_extent("original").has_value());
    CHECK(!aff::reasoner_coords_extent("model0x5").has_value());
    CHECK(!aff::reasoner_coords_extent("model12x").has_value());
    auto rn = aff::reasoner_resize_from_name("smart_resize");
    CHECK(rn.has_value() && rn.value() == aff::reasoner_resize::smart_resize);
    CHECK(!aff::reasoner_resize_from_name("bicubic").has_value());
}

TEST(pil_bilinear_downscale_by_two_hand_computed) {
    // 4 -> 2: scale 2, support 2. Output 0: center 1.0, taps x = 0, 1, 2 with triangle weights
    // 0.75, 0.75, 0.25 (normalised 3/7, 3/7, 1/7); output 1: center 3.0, taps 1, 2, 3: 1/7, 3/7, 3/7.
    // Row [0, 70, 140, 210]: (3*70 + 140) / 7 = 50; (70 + 3*140 + 3*210) / 7 = 160.
    aff::rgb_image im;
    im.width = 4;
    im.height = 1;
    const uint8_t v[4] = {0, 70, 140, 210};
    for (int x = 0; x < 4; ++x)
        for (int c = 0; c < 3; ++c) im.pixels.push_back(uint8_t(v[x] / (c + 1)));
    aff::rgb_image out = aff::rgb_resize_pil_bilinear(im, {2, 1});
    CHECK_EQ(out.width, 2);
    CHECK_EQ(out.height, 1);
    CHECK_EQ(int(out.pixels[0]), 50);
    CHECK_EQ(int(out.pixels[3]), 160);
    // Channel 1 holds [0, 35, 70, 105]: 25 and 80.
    CHECK_EQ(int(out.pixels[1]), 25);
    CHECK_EQ(int(out.pixels[4]), 80);
}

TEST(pil_bilinear_upscale_and_separable_2d) {
    // 2 -> 4: scale 0.5, support 1. Centers 0.25, 0.75, 1.25, 1.75: out0 = a (only tap x=0 in range),
    // out1 = 0.75a + 0.25b, out2 = 0.25a + 0.75b, out3 = b. [0, 200] -> [0, 50, 150, 200].
    aff::rgb_image im = solid(2, 1, 0, 0, 0);
    im.pixels[3] = im.pixels[4] = im.pixels[5] = 200;
    aff::rgb_image up = aff::rgb_resize_pil_bilinear(im, {4, 1});
    CHECK_EQ(int(up.pixels[0]), 0);
    CHECK_EQ(int(up.pixels[3]), 50);
    CHECK_EQ(int(up.pixels[6]), 150);
    CHECK_EQ(int(up.pixels[9]), 200);
    // Vertical: the same vector along a column (1x2 -> 1x4).
    aff::rgb_image col = solid(1, 2, 0, 0, 0);
    col.pixels[3] = 200;
    aff::rgb_image colup = aff::rgb_resize_pil_bilinear(col, {1, 4});
    CHECK_EQ(int(colup.pixels[3]), 50);
    CHECK_EQ(int(colup.pixels[6]), 150);
    // Uniform images stay uniform at any size pair.
    aff::rgb_image u = solid(997, 613, 137, 12, 250);
    aff::rgb_image s = aff::rgb_resize_pil_bilinear(u, {840, 840});
    CHECK_EQ(s.width, 840);
    bool uniform = true;
    for (size_t i = 0; i < s.pixels.size(); i += 3)
        uniform &= s.pixels[i] == 137 && s.pixels[i + 1] == 12 && s.pixels[i + 2] == 250;
    CHECK(uniform);
    // Same size: a copy; empty target: empty.
    aff::rgb_image same = aff::rgb_resize_pil_bilinear(im, {2, 1});
    CHECK(same.pixels == im.pixels);
    CHECK(aff::rgb_resize_pil_bilinear(im, {0, 3}).pixels.empty());
}

TEST(prepare_encodes_png_losslessly_and_jpeg) {
    aff::rgb_image im = solid(320, 200, 10, 20, 30);
    for (int x = 0; x < 320; ++x) im.pixels[size_t(x) * 3] = uint8_t(x % 256);  // a gradient on row 0
    auto r = aff::reasoner_image_prepare(im);
    CHECK(r.has_value());
    if (!r) return;
    CHECK_EQ(r->mime, std::string("image/png"));
    CHECK_EQ(r->plan.coords, std::string("model840"));
    auto back = aff::image_decode_rgb(r->bytes.data(), r->bytes.size());
    CHECK(back.has_value());
    if (back) {
        CHECK_EQ(back->width, 840);
        CHECK_EQ(back->height, 840);
        CHECK(back->pixels == aff::rgb_resize_pil_bilinear(im, {840, 840}).pixels);
    }
    aff::reasoner_image_options o;
    o.encoding = aff::image_encoding::jpeg;
    o.jpeg_quality = 80;
    o.resize = aff::reasoner_resize::smart_resize;
    auto j = aff::reasoner_image_prepare(im, o);
    CHECK(j.has_value());
    if (j) {
        CHECK_EQ(j->mime, std::string("image/jpeg"));
        CHECK(j->bytes.size() > 4 && j->bytes[0] == 0xFF && j->bytes[1] == 0xD8);
        auto p = aff::image_probe(j->bytes.data(), j->bytes.size());
        CHECK(p.has_value() && p.value() == (aff::extent{308, 196}));  // round(320/28)=11, round(200/28)=7
    }
    o.jpeg_quality = 0;
    CHECK(!aff::reasoner_image_prepare(im, o).has_value());
    aff::rgb_image broken = im;
    broken.pixels.pop_back();
    CHECK(!aff::reasoner_image_prepare(broken).has_value());
}

AFF_TEST_MAIN()
