// The segmenter factory (segmenters.h).
#include "backends/segmenters.h"

#include <algorithm>

#include "backends/grabcut.h"
#include "backends/ort_sam.h"
#include "io/files.h"

namespace aff::native {

namespace {

error spec_error(std::string_view text, const std::string& what) {
    return make_error(
        errc::invalid_argument,
        "bad segmenter spec '" + std::string(text) + "': " + what + "; use " + segmenter_spec_forms,
        "--segmenter");
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

}  // namespace

result<segmenter_spec> segmenter_spec_parse(std::string_view text) {
    segmenter_spec spec;
    spec.text = std::string(text);
    const std::string_view t = trim(text);
    if (t.empty()) return spec_error(text, "it is empty");
    const size_t colon = t.find(':');
    const std::string_view kind = t.substr(0, colon);
    if (kind == "grabcut") {
        if (colon != std::string_view::npos) return spec_error(text, "grabcut takes no arguments");
        spec.kind = segmenter_kind::grabcut;
        return spec;
    }
    if (kind == "sam2") {
        spec.kind = segmenter_kind::sam2;
    } else if (kind == "sam" || kind == "sam1") {
        spec.kind = segmenter_kind::sam1;
    } else {
        return spec_error(text, "unknown segmenter '" + std::string(kind) + "'");
    }
    if (colon == std::string_view::npos)
        return spec_error(text, std::string(kind) + " needs its encoder and decoder ONNX files");
    const std::string_view files = t.substr(colon + 1);
    const size_t comma = files.find(',');
    if (comma == std::string_view::npos)
        return spec_error(text, "give the encoder and the decoder separated by a comma");
    if (files.find(',', comma + 1) != std::string_view::npos)
        return spec_error(
            text, "more than one comma (paths holding a comma are not supported: link the files elsewhere)");
    spec.encoder = std::string(trim(files.substr(0, comma)));
    spec.decoder = std::string(trim(files.substr(comma + 1)));
    if (spec.encoder.empty()) return spec_error(text, "the encoder path is empty");
    if (spec.decoder.empty()) return spec_error(text, "the decoder path is empty");
    return spec;
}

result<std::unique_ptr<image_segmenter>> segmenter_create(const segmenter_spec& spec,
                                                          const segmenter_options& opt) {
    if (spec.kind == segmenter_kind::grabcut) {
        std::unique_ptr<image_segmenter> g = grabcut_create();
        return g;
    }
    const char* kind = spec.kind == segmenter_kind::sam2 ? "sam2" : "sam";
    if (!ort_available())
        return make_error(
            errc::unsupported,
            std::string("--segmenter ") + kind +
                ": this build has no ONNX Runtime; run tools/setup.sh (installs it into build/third_party) "
                "and rebuild, or use --segmenter grabcut",
            "--segmenter");
    for (const std::string* f : {&spec.encoder, &spec.decoder}) {
        if (!file_exists(*f)) {
            error e = make_error(errc::io_error,
                                 std::string(f == &spec.encoder ? "encoder" : "decoder") +
                                     " model file not found: check the path given to --segmenter",
                                 "--segmenter");
            e.file = *f;
            return e;
        }
    }
    ort_sam_options o;
    o.threads = opt.threads;
    o.cuda = opt.cuda;
    o.cache_dir = opt.cache_dir;
    o.max_pixels = opt.max_pixels;
    return ort_sam_create(spec.kind == segmenter_kind::sam2 ? sam_contract::sam2 : sam_contract::sam1,
                          spec.encoder, spec.decoder, o);
}

bool segmenter_parallel_instances(const segmenter_spec& spec) {
    return spec.kind == segmenter_kind::grabcut;
}

std::string segmenter_last_note(const image_segmenter& seg) {
    if (const auto* g = dynamic_cast<const grabcut_segmenter*>(&seg)) return g->last_note();
    return {};
}

}  // namespace aff::native
