// bench_sam.cpp - what our own code costs around a SAM / SAM 2 call on a 1920 x 1080 image: the encoder's
// input tensor (aff::sam_encoder_tensor), the prompt encoding (aff::sam_prompt_encode) and the mask
// post-processing (aff::sam_low_res_to_mask, aff::sam_logits_to_mask), beside the models' own run time
// through ONNX Runtime and the embedding cache's read/write.
//
// A benchmark, never a test: it prints figures and asserts no timing (it exits 1 only when a call it
// times fails).
//
//   cmake --build build --target bench_sam && build/bin/bench_sam [--models DIR] [--reps R] [--threads N]
//
// The models are tools/gen_test_models.py's tiny analytic ones (a few KB, built into
// build/bench/sam_models): their "encoder" is three average poolings and their "decoder" a few
// element-wise ops on 256 x 256 maps, so their run times are mostly ONNX Runtime's own overhead (the
// session run, input/output tensors, the SAM decoder's resize to full resolution), not a model. Real
// models cost far more: ViT-H encoder ~0.15 s on an A100 and seconds on a CPU, decoder ~20 ms on a CPU
// (ref: docs/reference/sam-onnx.md); our pre/post-processing is to be compared with those.
//
// Timing: std::chrono::steady_clock, one untimed warm-up call, then R reps (default 5) each repeating
// the call for at least 0.1 s; best and median per call are printed.
#include <onnxruntime_cxx_api.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "aff/sam.h"
#include "aff/segmenter.h"
#include "backends/ort_sam.h"
#include "io/embed_cache.h"
#include "io/files.h"

namespace {

constexpr int kW = 1920, kH = 1080;

struct timing {
    double best = 0, median = 0;  // seconds per call
};

timing time_it(int reps, const std::function<void()>& fn) {
    fn();  // warm-up
    std::vector<double> per;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        int64_t n = 0;
        double el = 0;
        do {
            fn();
            ++n;
            el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        } while (el < 0.1);
        per.push_back(el / double(n));
    }
    std::sort(per.begin(), per.end());
    return {per.front(), per[per.size() / 2]};
}

void row(const char* what, const timing& t, const char* note = "") {
    auto fmt = [](double s) {
        char b[32];
        if (s < 1e-3)
            std::snprintf(b, sizeof b, "%8.2f us", s * 1e6);
        else
            std::snprintf(b, sizeof b, "%8.3f ms", s * 1e3);
        return std::string(b);
    };
    std::printf("  %-46s %s  %s  %s\n", what, fmt(t.best).c_str(), fmt(t.median).c_str(), note);
}

bool fail(const std::string& what, const aff::error& e) {
    std::fprintf(stderr, "bench_sam: %s: %s\n", what.c_str(), aff::error_string(e).c_str());
    return false;
}

bool bench_contract(aff::sam_contract c, const std::string& dir, const char* enc, const char* dec, int reps,
                    int threads) {
    std::vector<uint8_t> rgb(size_t(kW) * kH * 3);
    for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = uint8_t((i * 2654435761u) >> 24);
    const aff::sam_frame f = aff::sam_frame_make(c, {kW, kH});
    const bool sam1 = c == aff::sam_contract::sam1;
    std::printf("\n%s (%s + %s), %d x %d image, frame %d x %d\n", sam1 ? "SAM" : "SAM 2", enc, dec, kW, kH,
                f.resized.width, f.resized.height);
    std::printf("  %-46s %11s  %11s\n", "per call", "best", "median");

    // Our pre-processing.
    const aff::sam_encoder_input kind =
        sam1 ? aff::sam_encoder_input::sam1_hwc : aff::sam_encoder_input::sam2_nchw;
    size_t sink = 0;
    row(sam1 ? "sam_encoder_tensor (sam1_hwc: resize)" : "sam_encoder_tensor (sam2_nchw: stretch+norm)",
        time_it(reps, [&] { sink += aff::sam_encoder_tensor(f, rgb.data(), kind).data.size(); }), "ours");
    if (sam1)
        row("sam_encoder_tensor (sam1_nchw: resize+norm+pad)",
            time_it(
                reps,
                [&] {
                    sink +=
                        aff::sam_encoder_tensor(f, rgb.data(), aff::sam_encoder_input::sam1_nchw).data.size();
                }),
            "ours");

    aff::native::ort_sam_options opt;
    opt.threads = threads;
    auto seg = aff::native::ort_sam_create(c, dir + "/" + enc, dir + "/" + dec, opt);
    if (!seg) return fail("ort_sam_create", seg.error());
    bool ok_all = true;
    row("set_image (pre-processing + encoder run)",
        time_it(reps, [&] { ok_all = ok_all && (*seg)->set_image(rgb.data(), kW, kH, "").has_value(); }),
        "tiny model: mostly ORT overhead");
    if (!ok_all) return fail("set_image", aff::make_error(aff::errc::unsupported, "failed"));

    // Prompt encoding.
    aff::sam_prompt_input in;
    in.points = {{960, 540}};
    in.labels = {1};
    in.box = aff::box{400, 200, 1500, 900};
    row("sam_prompt_encode (1 click + box)",
        time_it(reps,
                [&] {
                    auto p = aff::sam_prompt_encode(f, in, aff::sam_prompt_defaults(c));
                    sink += size_t(p->count());
                }),
        "ours");

    // The decoder through the backend (prompt + ORT run + post-processing + copies).
    aff::seg_request req;
    req.points = in.points;
    req.labels = in.labels;
    req.box = in.box;
    aff::result<aff::seg_result> last = aff::make_error(aff::errc::unsupported, "not run");
    row("segment (prompt + decoder run + mask)", time_it(reps, [&] { last = (*seg)->segment(req); }),
        !sam1                        ? "tiny model: mostly ORT overhead"
        : std::strstr(dec, "lowres") ? "tiny model; mask by sam_low_res_to_mask"
                                     : "tiny model; the graph resizes 4 candidates to H x W");
    if (!last) return fail("segment", last.error());

    // Our post-processing on the decoder's logits.
    const std::vector<float> low = last->low_res;
    row("sam_low_res_to_mask (256 -> 1920 x 1080)",
        time_it(reps, [&] { sink += size_t(aff::sam_low_res_to_mask(f, low.data()).width()); }),
        sam1 ? "ours (two bilinear stages, composed)" : "ours (one bilinear stage)");
    if (sam1) {
        std::vector<float> full(size_t(kW) * kH);
        for (size_t i = 0; i < full.size(); ++i) full[i] = float(int(i % 7) - 3);
        row("sam_logits_to_mask (full-res threshold)",
            time_it(reps, [&] { sink += size_t(aff::sam_logits_to_mask(full.data(), kW, kH).width()); }),
            "ours");
    }

    // The embedding cache: what a hit costs instead of the encoder.
    auto encoder = aff::native::ort_sam_encoder_create(dir + "/" + enc, c, opt);
    if (!encoder) return fail("ort_sam_encoder_create", encoder.error());
    auto emb = (*encoder)->encode(rgb.data(), kW, kH);
    if (!emb) return fail("encode", emb.error());
    const std::string tmp =
        (std::filesystem::temp_directory_path() / ("bench_sam_" + std::to_string(::getpid()) + ".emb"))
            .string();
    row("embed_write (atomic, fsync)",
        time_it(reps, [&] { ok_all = ok_all && aff::native::embed_write(tmp, *emb).has_value(); }),
        sam1 ? "4 MiB" : "16 MiB");
    row("embed_read (read + checksum + copy)",
        time_it(reps, [&] { ok_all = ok_all && aff::native::embed_read(tmp).has_value(); }),
        sam1 ? "4 MiB" : "16 MiB");
    std::filesystem::remove(tmp);
    if (sink == 42) std::printf(" ");  // keep the results alive
    return ok_all;
}

}  // namespace

int main(int argc, char** argv) {
    std::string dir = AFF_BENCH_SAM_MODELS;
    int reps = 5, threads = 0;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--models" && i + 1 < argc)
            dir = argv[++i];
        else if (a == "--reps" && i + 1 < argc)
            reps = std::max(1, std::atoi(argv[++i]));
        else if (a == "--threads" && i + 1 < argc)
            threads = std::atoi(argv[++i]);
        else {
            std::fprintf(stderr, "usage: bench_sam [--models DIR] [--reps R] [--threads N]\n");
            return 2;
        }
    }
    std::printf("bench_sam: ONNX Runtime %s, models %s, intra-op threads %s\n",
                OrtGetApiBase()->GetVersionString(), dir.c_str(),
                threads > 0 ? std::to_string(threads).c_str() : "default");
    bool ok =
        bench_contract(aff::sam_contract::sam2, dir, "sam2_encoder.onnx", "sam2_decoder.onnx", reps, threads);
    ok = bench_contract(aff::sam_contract::sam1, dir, "sam1_encoder.onnx", "sam1_decoder.onnx", reps,
                        threads) &&
         ok;
    ok = bench_contract(aff::sam_contract::sam1, dir, "sam1_encoder.onnx", "sam1_decoder_lowres.onnx", reps,
                        threads) &&
         ok;
    std::printf(
        "\nThe model rows time tools/gen_test_models.py's tiny graphs: ONNX Runtime overhead, not SAM. Real\n"
        "models: encoder ~0.15 s (ViT-H, A100) to seconds (CPU); decoder ~20 ms (CPU).\n");
    return ok ? 0 : 1;
}
