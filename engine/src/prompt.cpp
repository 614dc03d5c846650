// prompt.cpp - see aff/prompt.h.
#include "aff/prompt.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <stb/stb_image_write.h>

#include "aff/resample.h"

namespace aff {

namespace {

// ref: Affordance-R1 (hq-King/Affordance-R1) training dataset class, user_prompt after "<image>\n":
// the template with a comma after "</think>" and after "</rethink>" (affordance-r1.md section 6).
constexpr std::string_view k_r1_train_text =
    "Please answer \"{Question}\" with bboxs and points."
    "Analyze the functional properties of specific parts of each object in the image and carefully find all "
    "the part(s) that matches the problem."
    "Output the thinking process in <think> </think>, rethinking process in <rethink> </rethink> and final "
    "answer in <answer> </answer> tags."
    "Output the bbox(es) and point(s) and affordance tpye(s) inside the interested object(s) in JSON format."
    "i.e., <think> thinking process here </think>,"
    "<rethink> rethinking process here </rethink>,"
    "<answer>{Answer}</answer>";

// ref: evaluation_scripts/evaluation_aff_r1.py QUESTION_TEMPLATE (and zero_shot.py): the same text
// without those two commas.
constexpr std::string_view k_r1_eval_text =
    "Please answer \"{Question}\" with bboxs and points."
    "Analyze the functional properties of specific parts of each object in the image and carefully find all "
    "the part(s) that matches the problem."
    "Output the thinking process in <think> </think>, rethinking process in <rethink> </rethink> and final "
    "answer in <answer> </answer> tags."
    "Output the bbox(es) and point(s) and affordance tpye(s) inside the interested object(s) in JSON format."
    "i.e., <think> thinking process here </think>"
    "<rethink> rethinking process here </rethink>"
    "<answer>{Answer}</answer>";

// ref: both Affordance-R1 scripts fill {Answer} with this two-item example.
constexpr std::string_view k_r1_answer =
    "[{\"bbox_2d\": [10,100,200,210], \"point_2d\": [30,110], \"affordance\": \"hold\"}, "
    "{\"bbox_2d\": [225,296,706,786], \"point_2d\": [302,410], \"affordance\": \"grasp\"}]";

// ref: VisionReasoner (JIA-Lab-research/VisionReasoner) vision_reasoner_model.py DETECTION_TEMPLATE.
constexpr std::string_view k_vr_text =
    "Please find \"{Question}\" with bboxs and points."
    "Compare the difference between object(s) and find the most closely matched object(s)."
    "Output the thinking process in <think> </think> and final answer in <answer> </answer> tags."
    "Output the bbox(es) and point(s) inside the interested object(s) in JSON format."
    "i.e., <think> thinking process here </think>"
    "<answer>{Answer}</answer>";
constexpr std::string_view k_vr_answer =
    "[{\"bbox_2d\": [10,100,200,210], \"point_2d\": [30,110]}, "
    "{\"bbox_2d\": [225,296,706,786], \"point_2d\": [302,410]}]";

// ref: zero_shot.py, "query reference: AffordanceLLM" (affordance-r1.md section 8).
constexpr std::string_view k_agd_text =
    "What part of the {object} should we interact with in order to {action} it?";

// Ours: the ReasonAff construction step (paper: GPT-4o rewrites direct instructions with an HOI
// image as context). Not a published text.
constexpr std::string_view k_rewrite_system =
    "You write instructions for an affordance grounding dataset. You answer with JSON only.";
constexpr std::string_view k_rewrite_text =
    "The first image shows a {Object}. The region to find is its {Part}, the part used to {Affordance} it. "
    "A second image, when present, shows a person interacting with such an object; use it only as context.\n"
    "Direct instruction: \"{Instruction}\"\n"
    "Rewrite the direct instruction as one implicit request a person in this scene might make: state the "
    "goal or the situation, not the part. Do not name the part ({Part}) or a synonym of it, do not say where "
    "it is, and do not copy the direct instruction. Use one or two natural sentences.\n"
    "Reply with exactly this JSON and nothing else: {\"instruction\": \"<the rewritten instruction>\"}";

constexpr std::string_view k_system_qwen = "You are a helpful assistant.";

std::vector<prompt_template> make_registry() {
    std::vector<prompt_template> v;
    prompt_template t;
    t = {};
    t.key = "affordance-r1/eval@1";
    t.id = "affordance-r1/eval";
    t.kind = prompt_kind::reasoner;
    // Qwen2.5-VL's chat template inserts this system text when none is given, as in the evaluation
    // script; sending it explicitly gives the same tokens and works with servers that do not.
    t.system = k_system_qwen;
    t.text = k_r1_eval_text;
    t.answer_example = k_r1_answer;
    t.strip_chars = ".\"?!";
    t.description =
        "Affordance-R1 evaluation prompt (the published numbers); question lower().strip('.\"?!')";
    t.ref = "hq-King/Affordance-R1 evaluation_scripts/evaluation_aff_r1.py";
    v.push_back(t);

    t = {};
    t.key = "affordance-r1/train@1";
    t.id = "affordance-r1/train";
    t.kind = prompt_kind::reasoner;
    t.system = k_system_qwen;  // ref: affordance-r1.md section 6
    t.text = k_r1_train_text;
    t.answer_example = k_r1_answer;
    t.strip_chars = ".";
    t.after_image = "\n";  // the training text is "<image>\n" + template
    t.description = "Affordance-R1 training (GRPO) prompt; two more commas; question lower().strip('.')";
    t.ref = "hq-King/Affordance-R1 verl/utils/rl_dataset.py user_prompt";
    v.push_back(t);

    t = {};
    t.key = "affordance-r1/zero-shot@1";
    t.id = "affordance-r1/zero-shot";
    t.kind = prompt_kind::reasoner;
    t.system = k_system_qwen;
    t.text = k_r1_eval_text;
    t.answer_example = k_r1_answer;
    t.strip_chars = ".";
    t.description = "Affordance-R1 AGD20K/UMD zero-shot: evaluation text, question lower().strip('.')";
    t.ref = "hq-King/Affordance-R1 zero_shot.py";
    v.push_back(t);

    t = {};
    t.key = "visionreasoner@1";
    t.id = "visionreasoner";
    t.kind = prompt_kind::reasoner;
    t.system = k_system_qwen;
    t.text = k_vr_text;
    t.answer_example = k_vr_answer;
    t.strip_chars = ".\"?!";
    t.description = "VisionReasoner / Seg-Zero detection prompt; question lower().strip('.\"?!')";
    t.ref = "JIA-Lab-research/VisionReasoner vision_reasoner/models/vision_reasoner_model.py";
    v.push_back(t);

    t = {};
    t.key = "agd20k-query@1";
    t.id = "agd20k-query";
    t.kind = prompt_kind::instruction;
    t.text = k_agd_text;
    t.description = "AGD20K / UMD instruction from object + action (underscores kept)";
    t.ref = "hq-King/Affordance-R1 zero_shot.py (after AffordanceLLM)";
    v.push_back(t);

    t = {};
    t.key = "reasonaff-rewrite@1";
    t.id = "reasonaff-rewrite";
    t.kind = prompt_kind::rewrite;
    t.system = k_rewrite_system;
    t.text = k_rewrite_text;
    t.description = "ReasonAff construction: direct instruction -> implicit, non-leaking one (ours)";
    t.ref = "ours, after the paper's ReasonAff construction (GPT-4o with an HOI image)";
    v.push_back(t);
    return v;
}

bool ascii_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

}  // namespace

const char* prompt_kind_name(prompt_kind k) {
    switch (k) {
        case prompt_kind::reasoner:
            return "reasoner";
        case prompt_kind::instruction:
            return "instruction";
        case prompt_kind::rewrite:
            return "rewrite";
    }
    return "?";
}

const std::vector<prompt_template>& prompt_templates() {
    static const std::vector<prompt_template> r = make_registry();
    return r;
}

std::string prompt_known_keys() {
    std::string s;
    for (const auto& t : prompt_templates()) {
        if (!s.empty()) s += ", ";
        s += t.key;
    }
    return s;
}

result<const prompt_template*> prompt_find(std::string_view key_or_id) {
    const prompt_template* best = nullptr;
    for (const auto& t : prompt_templates()) {
        if (t.key == key_or_id) return &t;
        if (t.id == key_or_id && (!best || t.version > best->version)) best = &t;
    }
    if (best) return best;
    return make_error(
        errc::unknown_id,
        "unknown prompt template '" + std::string(key_or_id) + "'; known: " + prompt_known_keys(), "prompt");
}

std::string prompt_question(std::string_view instruction, std::string_view strip_chars) {
    std::string s(instruction);
    for (char& c : s)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    size_t b = 0, e = s.size();
    while (b < e && strip_chars.find(s[b]) != std::string_view::npos) ++b;
    while (e > b && strip_chars.find(s[e - 1]) != std::string_view::npos) --e;
    return s.substr(b, e - b);
}

result<std::string> prompt_render(const prompt_template& t, const prompt_vars& vars) {
    struct slot {
        std::string_view name;
        const std::string* value;
        const char* var;
    };
    std::string question, answer(t.answer_example);
    std::vector<slot> slots;
    switch (t.kind) {
        case prompt_kind::reasoner:
            question = prompt_question(vars.instruction, t.strip_chars);
            slots = {{"{Question}", &question, "instruction"}, {"{Answer}", &answer, "answer"}};
            break;
        case prompt_kind::instruction:
            slots = {{"{object}", &vars.object, "object"}, {"{action}", &vars.affordance, "affordance"}};
            break;
        case prompt_kind::rewrite:
            slots = {{"{Object}", &vars.object, "object"},
                     {"{Part}", &vars.part, "part"},
                     {"{Affordance}", &vars.affordance, "affordance"},
                     {"{Instruction}", &vars.instruction, "instruction"}};
            break;
    }
    // A variable the template uses must be non-empty (whitespace only counts as empty).
    auto blank = [](std::string_view s) { return std::all_of(s.begin(), s.end(), ascii_space); };
    if (t.kind == prompt_kind::reasoner && blank(vars.instruction))
        return make_error(errc::invalid_argument,
                          "template " + std::string(t.key) + " needs an instruction, got an empty one",
                          "instruction");
    for (const slot& s : slots)
        if (t.text.find(s.name) != std::string_view::npos && t.kind != prompt_kind::reasoner &&
            blank(*s.value))
            return make_error(errc::invalid_argument,
                              "template " + std::string(t.key) + " needs '" + s.var + "', got an empty value",
                              s.var);
    std::string out(t.after_image);
    out.reserve(t.after_image.size() + t.text.size() + 256);
    std::string_view rest = t.text;
    while (!rest.empty()) {
        size_t brace = rest.find('{');
        if (brace == std::string_view::npos) {
            out.append(rest);
            break;
        }
        out.append(rest.substr(0, brace));
        rest.remove_prefix(brace);
        bool filled = false;
        for (const slot& s : slots) {
            if (rest.substr(0, s.name.size()) == s.name) {
                out += *s.value;
                rest.remove_prefix(s.name.size());
                filled = true;
                break;
            }
        }
        if (!filled) {  // a literal brace (the rewrite prompt's JSON example)
            out.push_back('{');
            rest.remove_prefix(1);
        }
    }
    return out;
}

std::string prompt_agd20k_query(std::string_view object, std::string_view action) {
    prompt_vars v;
    v.object = std::string(object);
    v.affordance = std::string(action);
    auto t = prompt_find("agd20k-query@1");
    assert(t);
    auto r = prompt_render(*t.value(), v);
    return r ? r.value() : std::string();
}

// ---- Image preparation ---------------------------------------------------------------------------

const char* reasoner_resize_name(reasoner_resize r) {
    switch (r) {
        case reasoner_resize::squash:
            return "squash";
        case reasoner_resize::smart_resize:
            return "smart_resize";
        case reasoner_resize::none:
            return "none";
    }
    return "?";
}

result<reasoner_resize> reasoner_resize_from_name(std::string_view name) {
    for (reasoner_resize r : {reasoner_resize::squash, reasoner_resize::smart_resize, reasoner_resize::none})
        if (name == reasoner_resize_name(r)) return r;
    return make_error(errc::invalid_argument,
                      "unknown resize '" + std::string(name) + "'; use squash, smart_resize or none",
                      "resize");
}

const char* image_encoding_name(image_encoding e) {
    return e == image_encoding::png ? "png" : "jpeg";
}

namespace {
std::string coords_name(extent e) {
    if (e == model840) return "model840";
    return "model" + std::to_string(e.width) + "x" + std::to_string(e.height);
}
}  // namespace

result<reasoner_image_plan> reasoner_image_plan_make(extent original, const reasoner_image_options& opt) {
    if (original.width <= 0 || original.height <= 0)
        return make_error(errc::invalid_argument,
                          "image size " + std::to_string(original.width) + "x" +
                              std::to_string(original.height) + " is empty",
                          "image");
    reasoner_image_plan p;
    p.original = original;
    p.resize = reasoner_resize_name(opt.resize);
    switch (opt.resize) {
        case reasoner_resize::squash:
            if (opt.model.width <= 0 || opt.model.height <= 0)
                return make_error(errc::invalid_argument, "the model size must be positive", "model");
            p.sent = p.answer_space = opt.model;
            break;
        case reasoner_resize::smart_resize:
        case reasoner_resize::none: {
            result<extent> s = smart_resize(original, opt.smart);
            if (!s) return s.error();
            p.sent = opt.resize == reasoner_resize::none ? original : s.value();
            p.answer_space = s.value();
            break;
        }
    }
    p.coords = coords_name(p.answer_space);
    return p;
}

result<extent> reasoner_coords_extent(std::string_view coords) {
    if (coords == "model840") return model840;
    auto bad = [&] {
        return make_error(errc::invalid_argument,
                          "coords '" + std::string(coords) + "' is not a model space (model840 or modelWxH)",
                          "coords");
    };
    if (coords.substr(0, 5) != "model") return bad();
    std::string_view rest = coords.substr(5);
    size_t x = rest.find('x');
    if (x == std::string_view::npos || x == 0 || x + 1 >= rest.size()) return bad();
    auto parse = [](std::string_view s, int& out) {
        if (s.size() > 6) return false;
        int v = 0;
        for (char c : s) {
            if (c < '0' || c > '9') return false;
            v = v * 10 + (c - '0');
        }
        out = v;
        return v > 0;
    };
    extent e;
    if (!parse(rest.substr(0, x), e.width) || !parse(rest.substr(x + 1), e.height)) return bad();
    return e;
}

rgb_image rgb_resize_pil_bilinear(const rgb_image& img, extent to) {
    return rgb_resize_pil(img, to, resample_filter::bilinear);  // resample.h: Pillow's resampling
}

namespace {
void append_bytes(void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(ctx);
    const auto* p = static_cast<const uint8_t*>(data);
    v->insert(v->end(), p, p + size);
}
}  // namespace

std::vector<uint8_t> rgb_encode_png(const rgb_image& img) {
    if (img.width <= 0 || img.height <= 0 || img.pixels.size() != size_t(img.width) * size_t(img.height) * 3)
        return {};
    return png_encode_rgb(img.pixels.data(), img.width, img.height);
}

std::vector<uint8_t> rgb_encode_jpeg(const rgb_image& img, int quality) {
    std::vector<uint8_t> out;
    if (img.width <= 0 || img.height <= 0 || img.pixels.size() != size_t(img.width) * size_t(img.height) * 3)
        return out;
    quality = std::clamp(quality, 1, 100);
    stbi_write_jpg_to_func(append_bytes, &out, img.width, img.height, 3, img.pixels.data(), quality);
    return out;
}

result<reasoner_image> reasoner_image_prepare(const rgb_image& img, const reasoner_image_options& opt) {
    if (img.width <= 0 || img.height <= 0 || img.pixels.size() != size_t(img.width) * size_t(img.height) * 3)
        return make_error(errc::invalid_argument,
                          "the image is empty or its pixel buffer does not hold width*height*3 bytes",
                          "image");
    if (opt.encoding == image_encoding::jpeg && (opt.jpeg_quality < 1 || opt.jpeg_quality > 100))
        return make_error(errc::invalid_argument,
                          "JPEG quality " + std::to_string(opt.jpeg_quality) + " is outside 1..100",
                          "jpeg_quality");
    result<reasoner_image_plan> plan = reasoner_image_plan_make({img.width, img.height}, opt);
    if (!plan) return plan.error();
    reasoner_image r;
    r.plan = std::move(plan.value());
    const bool same = r.plan.sent == extent{img.width, img.height};
    rgb_image resized;
    if (!same) resized = rgb_resize_pil_bilinear(img, r.plan.sent);
    const rgb_image& use = same ? img : resized;
    if (opt.encoding == image_encoding::png) {
        r.bytes = rgb_encode_png(use);
        r.mime = "image/png";
    } else {
        r.bytes = rgb_encode_jpeg(use, opt.jpeg_quality);
        r.mime = "image/jpeg";
    }
    if (r.bytes.empty()) return make_error(errc::invalid_argument, "the image could not be encoded", "image");
    return r;
}

}  // namespace aff
