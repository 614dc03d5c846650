// `affordance embed`: SAM / SAM 2 image embeddings of a dataset's images, computed once into the
// embedding cache (io/embed_cache.h, docs/formats.md "Embedding cache, version 1") so that later runs
// (`affordance segment --cache`, the studio) only run the cheap decoder.
//
//   affordance embed --data DIR --encoder ENC.onnx [--contract sam|sam2] --out CACHE [--threads N]
//
// Resumable: an image whose cache file exists and checks out is skipped; a corrupt or mismatched file
// is recomputed. Undecodable, unreadable or too-large images are reported by path and skipped (exit 1
// at the end, after every other image is done). Progress goes to stderr (n/N, rate, ETA), the summary to
// stdout.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include "aff/image.h"
#include "backends/ort_sam.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/embed_cache.h"
#include "io/files.h"

namespace aff::cli {

namespace {

struct embed_opts {
    std::string data, encoder, contract, out;
    int threads = 0;
    bool cuda = false;
    int64_t max_pixels = 100'000'000;
};

std::string duration_text(double s) {
    if (!(s >= 0) || s > 1e7) return "?";
    const long t = long(s + 0.5);
    char buf[32];
    if (t >= 3600)
        std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
    else if (t >= 60)
        std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
    else
        std::snprintf(buf, sizeof buf, "%lds", t);
    return buf;
}

class progress {
public:
    explicit progress(size_t total)
        : total_(total), tty_(::isatty(2) != 0), start_(clock::now()), last_(start_) {}

    // After image `done` (1-based) of which `computed` ran the encoder.
    void update(size_t done, size_t computed, bool final = false) {
        if (done == total_ && !final) return;  // the final line follows
        const auto now = clock::now();
        if (!final && !tty_ && now - last_ < std::chrono::seconds(2)) return;
        last_ = now;
        const double elapsed = std::chrono::duration<double>(now - start_).count();
        const double rate = elapsed > 0 ? double(computed) / elapsed : 0;
        // ETA assumes the remaining images all need the encoder (cached ones go faster).
        const double eta = computed > 0 ? double(total_ - done) * elapsed / double(computed) : -1;
        char line[160];
        std::snprintf(line, sizeof line, "embed: %zu/%zu images, %.2f img/s, ETA %s", done, total_, rate,
                      done == total_ ? "0s" : duration_text(eta).c_str());
        if (tty_)
            std::fprintf(stderr, "\r%s\033[K%s", line, final ? "\n" : "");
        else
            std::fprintf(stderr, "%s\n", line);
        std::fflush(stderr);
    }
    // A message while the progress line is showing.
    void message(const std::string& text) {
        if (tty_) std::fprintf(stderr, "\r\033[K");
        std::fprintf(stderr, "%s\n", text.c_str());
    }

private:
    using clock = std::chrono::steady_clock;
    size_t total_;
    bool tty_;
    clock::time_point start_, last_;
};

int run_embed(const embed_opts& o) {
    std::optional<sam_contract> contract;
    if (o.contract == "sam")
        contract = sam_contract::sam1;
    else if (o.contract == "sam2")
        contract = sam_contract::sam2;
    else if (!o.contract.empty()) {
        print_error(make_error(errc::invalid_argument,
                               "unknown contract '" + o.contract + "': use sam or sam2", "--contract"));
        return 2;
    }
    if (!native::ort_available()) {
        print_error(make_error(errc::unsupported,
                               "this build has no ONNX Runtime: run tools/setup.sh (installs it into "
                               "build/third_party), reconfigure and rebuild",
                               "--encoder"));
        return 1;
    }
    result<native::dataset> ds = native::dataset_load(o.data);
    if (!ds) {
        print_error(ds.error());
        return 1;
    }
    native::ort_sam_options so;
    so.threads = o.threads;
    so.cuda = o.cuda;
    so.max_pixels = o.max_pixels;
    result<std::unique_ptr<native::sam_encoder>> enc =
        native::ort_sam_encoder_create(o.encoder, contract, so);
    if (!enc) {
        print_error(enc.error());
        return 1;
    }
    native::sam_encoder& encoder = **enc;
    const std::string model_dir = native::path_join(o.out, encoder.model_hash());
    status made = native::make_dirs(model_dir);
    if (!made) {
        print_error(made.error());
        return 1;
    }

    // The dataset's images, each once, in file order.
    std::vector<std::string> images;
    std::unordered_set<std::string> seen;
    for (const sample& s : ds->samples)
        if (seen.insert(s.image).second) images.push_back(s.image);

    size_t computed = 0, cached = 0, recomputed = 0;
    std::vector<std::string> failed;
    progress bar(images.size());
    for (size_t i = 0; i < images.size(); ++i) {
        const std::string path = native::path_join(ds->dir, images[i]);
        auto fail = [&](const error& e) {
            error shown = e;
            if (shown.file.empty()) shown.file = path;
            bar.message("skipped: " + error_string(shown));
            failed.push_back(path);
        };
        result<std::string> bytes = native::file_read(path);
        if (!bytes) {
            fail(bytes.error());
            bar.update(i + 1, computed);
            continue;
        }
        result<rgb_image> img =
            image_decode_rgb(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), o.max_pixels);
        bytes = std::string();
        if (!img) {
            fail(img.error());
            bar.update(i + 1, computed);
            continue;
        }
        const extent size{img->width, img->height};
        const std::string image_hash = native::embed_image_hash(img->pixels.data(), img->width, img->height);
        const std::string file = native::embed_cache_file(model_dir, image_hash);
        if (native::file_exists(file)) {
            result<native::sam_embedding> have = native::embed_read(file);
            status fits = have ? encoder.check(*have, size) : status(have.error());
            if (fits && have->image_hash != image_hash)
                fits =
                    make_error(errc::size_mismatch, "it belongs to another image (" + have->image_hash + ")");
            if (fits) {
                ++cached;
                bar.update(i + 1, computed);
                continue;
            }
            bar.message("recomputing " + file + " for " + path + ": " + fits.error().message);
            ++recomputed;
        }
        result<native::sam_embedding> e = encoder.encode(img->pixels.data(), img->width, img->height);
        if (!e) {
            fail(e.error());
            bar.update(i + 1, computed);
            continue;
        }
        e->image_hash = image_hash;
        status w = native::embed_write(file, *e);
        if (!w) {  // the cache folder is broken: stop rather than fail every image the same way
            bar.message("");
            print_error(w.error());
            return 1;
        }
        ++computed;
        bar.update(i + 1, computed);
    }
    bar.update(images.size(), computed, true);
    std::string replaced;
    if (recomputed > 0)
        replaced = " (" + std::to_string(recomputed) + " of them replaced a corrupt or mismatched file)";
    std::printf("embed: %zu images: %zu computed%s, %zu already cached, %zu skipped; cache %s\n",
                images.size(), computed, replaced.c_str(), cached, failed.size(), model_dir.c_str());
    if (!failed.empty()) {
        std::fprintf(stderr,
                     "embed: %zu images could not be embedded (listed above as 'skipped'); fix or remove "
                     "them and run again: the others are not recomputed\n",
                     failed.size());
        return 1;
    }
    return 0;
}

}  // namespace

void embed_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<embed_opts>();
    CLI::App* c = app.add_subcommand(
        "embed", "Compute the SAM / SAM 2 image embeddings of a dataset once, into an embedding cache");
    c->add_option("--data", o->data, "Dataset folder (with samples.jsonl)")->required();
    c->add_option("--encoder", o->encoder,
                  "Encoder ONNX file (SAM 2: `image` -> high_res_feats_0/1, image_embed; SAM: `input_image` "
                  "-> image_embeddings)")
        ->required();
    c->add_option("--contract", o->contract, "sam or sam2 (default: from the encoder's input name)");
    c->add_option("--out", o->out, "Cache folder; embeddings go to OUT/<model-hash>/<image-hash>.emb")
        ->required();
    c->add_option("--threads", o->threads, "ONNX Runtime intra-op threads (default: its own choice)");
    c->add_flag("--cuda", o->cuda, "Use the CUDA execution provider when this ONNX Runtime has it");
    c->add_option("--max-pixels", o->max_pixels, "Skip (and report) images with more pixels than this");
    c->callback([o, &exit_code] { exit_code = run_embed(*o); });
}

}  // namespace aff::cli
