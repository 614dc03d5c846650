// prompt.h - versioned prompt templates and the reasoner's image preparation.
//
// Every template has a stable key "id@version" (e.g. "affordance-r1/eval@1") that is written into
// every output line produced with it; a template's text never changes under the same key (a change
// gets a new version). docs/engine-prompts.md lists them all with their sources.
//
//   auto t = aff::prompt_find("affordance-r1/eval@1");          // or "affordance-r1/eval" (newest)
//   if (!t) { puts(aff::error_string(t.error()).c_str()); }     // unknown -> lists the known keys
//   aff::result<std::string> text = aff::prompt_render(*t.value(), {.instruction = s.instruction});
//
//   aff::reasoner_image_options o;                               // default: the 840x840 squash
//   aff::result<aff::reasoner_image> img = aff::reasoner_image_prepare(rgb, o);
//   // img->bytes (PNG), img->mime, img->coords == "model840"; map answers back with
//   // aff::box_model_to_original(b, img->original, img->sent)  (geometry.h).
//
// Template kinds:
//  - reasoner: the user text sent next to the image. {Question} is the normalised instruction, {Answer}
//    the template's fixed example answer. Normalisation = Python's str.lower() then str.strip(chars)
//    with the template's strip set (both ends), as the reference scripts do. Our lower() folds ASCII
//    A-Z only (Python also folds non-ASCII letters: instructions with such letters can differ).
//  - instruction: builds an instruction from object + affordance (the AGD20K / UMD zero-shot query).
//  - rewrite: the ReasonAff construction prompt (direct instruction -> implicit one), for a VLM.
// The judge prompt lives in judge.h.
//
// Coordinate spaces of the reasoner's answer (geometry.h): the model writes absolute pixels of the
// image it SAW. With the squash (default) that is 840x840, coords "model840". With smart_resize we send
// the image already resized to Qwen2.5-VL's smart_resize size w' x h' (multiples of 28), which the
// server's processor leaves unchanged, so the answer is in that space: coords "model{w'}x{h'}" and
// x_original = int(x * W / w' + 0.5), y_original = int(y * H / h' + 0.5) (the same rule as model840).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/status.h"

namespace aff {

enum class prompt_kind { reasoner, instruction, rewrite };
const char* prompt_kind_name(prompt_kind k);  // "reasoner" | "instruction" | "rewrite"

// A template. All views point to static storage owned by the registry.
struct prompt_template {
    std::string_view key;  // "id@version": recorded in every output line
    std::string_view id;   // "affordance-r1/eval"
    int version = 1;
    prompt_kind kind = prompt_kind::reasoner;
    std::string_view system;          // system message to send ("" = none)
    std::string_view text;            // the template: {Question} {Answer} (reasoner); {object} {action}
                                      // (instruction); {Object} {Part} {Affordance} {Instruction} (rewrite)
    std::string_view answer_example;  // what {Answer} becomes (reasoner)
    std::string_view strip_chars;     // reasoner: Python strip() set applied to the lower-cased question
    std::string_view after_image;     // text that followed the image in the reference ("\n" for the
                                      // training prompt's "<image>\n"); prompt_render prepends it
    std::string_view description;     // one line for --help and docs
    std::string_view ref;             // where the text comes from
};

// All templates, in a stable order.
const std::vector<prompt_template>& prompt_templates();
// "affordance-r1/train@1, affordance-r1/eval@1, ..." (for error messages and --help).
std::string prompt_known_keys();
// By exact key "id@N", or by bare id (the newest version). Unknown: errc::unknown_id, the message
// lists the known keys.
result<const prompt_template*> prompt_find(std::string_view key_or_id);

struct prompt_vars {
    std::string instruction;  // reasoner: the question; rewrite: the direct instruction
    std::string object;       // instruction / rewrite
    std::string part;         // rewrite
    std::string affordance;   // instruction (the action, underscores kept: "cut_with") / rewrite
};

// Python's s.lower().strip(chars) as the reference applies it to the question (ASCII lower-casing).
std::string prompt_question(std::string_view instruction, std::string_view strip_chars);

// The text to send: after_image + the template with its placeholders filled (left to right; the
// values are not re-scanned). Fails (invalid_argument, field names the variable) when a variable the
// template needs is empty.
result<std::string> prompt_render(const prompt_template& t, const prompt_vars& vars);

// The AGD20K zero-shot query, "What part of the {object} should we interact with in order to
// {action} it?" (template "agd20k-query@1"); the action keeps its underscores.
std::string prompt_agd20k_query(std::string_view object, std::string_view action);

// ---- Reasoner image preparation ---------------------------------------------------------------

enum class reasoner_resize {
    squash,        // default: resize to `model` (840x840) ignoring the aspect ratio, as the reference
    smart_resize,  // Qwen2.5-VL smart_resize of the original size (aspect kept, multiples of 28)
    none,          // send the original pixels; coords "original" only if the server does not resize:
                   // the answer space is then smart_resize(original) (the server's own resize)
};
const char* reasoner_resize_name(reasoner_resize r);  // "squash" | "smart_resize" | "none"
result<reasoner_resize> reasoner_resize_from_name(std::string_view name);

enum class image_encoding { png, jpeg };
const char* image_encoding_name(image_encoding e);  // "png" | "jpeg"

struct reasoner_image_options {
    reasoner_resize resize = reasoner_resize::squash;
    extent model = model840;                        // squash target (ref: affordance-r1.md section 2)
    smart_resize_params smart;                      // smart_resize limits (Qwen2.5-VL defaults)
    image_encoding encoding = image_encoding::png;  // PNG: lossless, the pixels the reference used
    int jpeg_quality = 90;                          // 1..100, JPEG only
};

// The size the image is sent at and the space of the answer, without touching pixels.
struct reasoner_image_plan {
    extent original;
    extent sent;          // what the server receives
    extent answer_space;  // what the model's coordinates refer to (== sent, except for `none`,
                          // where it is smart_resize(original))
    std::string coords;   // "model840" (squash to 840x840), "model{w}x{h}" otherwise
    std::string resize;   // reasoner_resize_name(), recorded next to the coords
};
result<reasoner_image_plan> reasoner_image_plan_make(extent original, const reasoner_image_options& opt = {});

// The answer space named by a `coords` string: "model840" -> 840x840, "model952x644" -> 952x644.
// "original" and anything else: errc::invalid_argument (the caller keeps original coordinates).
result<extent> reasoner_coords_extent(std::string_view coords);

// An encoded image ready for a data URL.
struct reasoner_image {
    reasoner_image_plan plan;
    std::vector<uint8_t> bytes;  // PNG or JPEG file bytes
    std::string mime;            // "image/png" | "image/jpeg"
    extent original() const { return plan.original; }
    extent sent() const { return plan.sent; }
};

// Resizes (PIL bilinear, below) and encodes. Errors: empty / inconsistent image (invalid_argument),
// smart_resize limits (invalid_argument, e.g. aspect ratio > 200).
result<reasoner_image> reasoner_image_prepare(const rgb_image& img, const reasoner_image_options& opt = {});

// 8-bit RGB resize reproducing Pillow's Image.resize(size, Image.BILINEAR), the filter of the
// reference's 840x840 squash: a triangle filter whose support grows with the reduction factor
// (antialiased, unlike OpenCV INTER_LINEAR), horizontal pass then vertical pass, 8-bit
// intermediate, 22-bit fixed-point weights. ref: Pillow src/libImaging/Resample.c (documented
// behaviour); evaluation_aff_r1.py image.resize((840, 840), PILImage.BILINEAR).
// Same size: a copy. Empty input or target: an empty image.
rgb_image rgb_resize_pil_bilinear(const rgb_image& img, extent to);

// Encoders on 8-bit RGB (stb_image_write). JPEG quality 1..100 (clamped), 4:2:0 as stb writes it.
std::vector<uint8_t> rgb_encode_png(const rgb_image& img);
std::vector<uint8_t> rgb_encode_jpeg(const rgb_image& img, int quality = 90);

}  // namespace aff
