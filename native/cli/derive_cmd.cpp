// `affordance derive`: GT boxes and points from GT masks, the Seg-Zero data recipe Affordance-R1 trains on
// (ref: docs/reference/affordance-r1.md section 3):
//  - box: the tight inclusive bounds [xmin, ymin, xmax, ymax] of the sample's GT mask union;
//  - point: the peak of the exact Euclidean distance transform inside the mask (default), or the
//    centroid (--point centroid; it may lie outside the mask). The peak counts pixels outside the
//    image as background (--point-border background, the default: the padded-border rule); the older
//    rule (--point-border image-edge) puts the point of a mask touching the edge on the edge;
//  - both in original pixels (gt.boxes, gt.points) and in the reasoner's 840 x 840 space
//    (`gt_model840`: {"boxes", "points"}, x' = int(x * 840 / W + 0.5), the training-data rule);
//  - optionally Seg-Zero's filter: prompt a segmenter with that box and point and keep the sample only
//    when the IoU of its mask with the GT is >= --min-iou (0.6).
// With --per-mask, one box and point per entry of gt.masks instead of one for the union.
// The dataset is rewritten atomically in place (dropped samples go to samples.dropped.jsonl), or
// written to --out (images linked, PNG masks and heat maps copied).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "aff/dataset.h"
#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/mask.h"
#include "aff/rle.h"
#include "aff/segmenter.h"
#include "backends/segmenters.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/dataset_writer.h"
#include "io/files.h"

namespace aff::cli {

namespace {

using ojson = nlohmann::ordered_json;

struct derive_options {
    std::string data, point = "peak", border = "background", filter, out;
    double min_iou = 0.6;
    int threads = 0;
    bool per_mask = false, quiet = false, copy_images = false;
};

bool walk_same(const std::string& a, const std::string& b) {
    std::error_code ec;
    return std::filesystem::exists(a, ec) && std::filesystem::equivalent(a, b, ec) && !ec;
}

struct derived {
    bool failed = false;
    std::string why;  // failure message
    bool empty = false;
    std::vector<box> boxes;
    std::vector<point> points;
    bool filtered = false;  // the filter ran
    double iou = 0;
    bool keep = true;
    std::string note;
};

// Box and point of one mask (RLE). The point is rle_point's: computed on the box grown by one pixel
// (never the whole mask, so a huge mask with a small foreground costs little), under `border`.
// Returns false for an empty mask; an error when even that window is too large to decode.
result<bool> box_and_point(const rle& r, point_method method, point_border border, box& b, point& p) {
    if (!rle_box(r, b)) return false;
    result<std::optional<point>> q = rle_point(r, method, border);
    if (!q) return q.error();
    if (!q->has_value()) return false;
    p = **q;
    return true;
}

template <class F>
void parallel_for(size_t n, unsigned threads, F&& fn) {
    threads = unsigned(std::min<size_t>(threads, std::max<size_t>(1, n)));
    if (threads <= 1) {
        for (size_t i = 0; i < n; ++i) fn(i, 0u);
        return;
    }
    std::atomic<size_t> next{0};
    std::exception_ptr first;  // an exception in a worker is rethrown here (main's handler reports it)
    std::mutex mu;
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < threads; ++k)
        pool.emplace_back([&, k] {
            try {
                for (size_t i; (i = next.fetch_add(1)) < n;) fn(i, k);
            } catch (...) {
                std::lock_guard<std::mutex> lk(mu);
                if (!first) first = std::current_exception();
                next = n;
            }
        });
    for (auto& t : pool) t.join();
    if (first) std::rethrow_exception(first);
}

// Sets `key` in a sample's extra JSON (other fields kept as they are).
void set_extra(sample& s, const char* key, const ojson& value) {
    ojson extra = s.extra_json.empty() ? ojson::object() : ojson::parse(s.extra_json, nullptr, false);
    if (!extra.is_object()) extra = ojson::object();
    extra[key] = value;
    s.extra_json = extra.dump();
}

int run_derive(const derive_options& o) {
    const auto t0 = std::chrono::steady_clock::now();
    point_method method;
    if (o.point == "peak" || o.point == "distance") {
        method = point_method::distance_peak;
    } else if (o.point == "centroid") {
        method = point_method::centroid;
    } else {
        std::fprintf(
            stderr,
            "error: --point must be 'peak' (distance-transform peak, the Seg-Zero recipe) or 'centroid'\n");
        return 2;
    }
    point_border border;
    if (o.border == "background") {
        border = point_border::background;
    } else if (o.border == "image-edge") {
        border = point_border::image_edge;
    } else {
        std::fprintf(stderr, "error: --point-border must be 'background' (default) or 'image-edge'\n");
        return 2;
    }
    if (!(o.min_iou >= 0 && o.min_iou <= 1)) {
        std::fprintf(stderr, "error: --min-iou must be in 0..1\n");
        return 2;
    }
    std::optional<native::segmenter_spec> spec;
    if (!o.filter.empty()) {
        result<native::segmenter_spec> sp = native::segmenter_spec_parse(o.filter);
        if (!sp) {
            print_error(sp.error());
            return 2;
        }
        spec = *sp;
    }
    result<native::dataset> loaded = native::dataset_load(o.data);
    if (!loaded) {
        print_error(loaded.error());
        std::fprintf(stderr, "run `affordance validate --data %s` for a list of every problem\n",
                     o.data.c_str());
        return 1;
    }
    native::dataset& ds = *loaded;
    const size_t n = ds.samples.size();
    unsigned threads =
        o.threads > 0 ? unsigned(o.threads) : std::max(1u, std::thread::hardware_concurrency());
    if (spec && !native::segmenter_parallel_instances(*spec)) threads = 1;
    threads = std::min<unsigned>(threads, unsigned(std::max<size_t>(1, n)));

    // One segmenter per worker (created up front: a bad spec or missing model fails before any work).
    std::vector<std::unique_ptr<image_segmenter>> segs;
    std::string seg_name;
    if (spec) {
        for (unsigned k = 0; k < threads; ++k) {
            result<std::unique_ptr<image_segmenter>> sg = native::segmenter_create(*spec);
            if (!sg) {
                print_error(sg.error());
                return 1;
            }
            segs.push_back(std::move(sg.value()));
        }
        seg_name = segs[0]->name();
    }

    std::vector<derived> res(n);
    std::vector<std::string> seg_image(threads);  // the image each worker's segmenter holds, and its size
    std::vector<extent> seg_size(threads);
    std::atomic<size_t> done{0};
    std::mutex progress_mu;
    auto last = std::chrono::steady_clock::now();
    auto work = [&](size_t i, unsigned worker) {
        const sample& s = ds.samples[i];
        derived& d = res[i];
        result<std::vector<rle>> parts = native::dataset_gt_parts(ds, s);
        if (!parts) {
            d.failed = true;
            d.why = error_string(parts.error());
        } else {
            result<rle> merged =
                parts->empty() ? result<rle>(rle_empty(s.height, s.width)) : rle_merge(*parts);
            if (!merged) {
                d.failed = true;
                d.why = "sample '" + s.id + "': " + error_string(merged.error());
                return;
            }
            const rle& uni = *merged;
            std::vector<const rle*> sources;
            if (o.per_mask) {
                for (const rle& p : *parts) sources.push_back(&p);
            } else {
                sources.push_back(&uni);
            }
            for (const rle* r : sources) {
                box b;
                point p;
                result<bool> got = box_and_point(*r, method, border, b, p);
                if (!got) {
                    d.failed = true;
                    d.why = "sample '" + s.id + "': GT mask " + error_string(got.error());
                    return;
                }
                if (*got) {
                    d.boxes.push_back(b);
                    d.points.push_back(p);
                }
            }
            d.empty = d.boxes.empty();
            status decodable = spec && !d.empty ? rle_check_decodable(s.height, s.width,
                                                                      "sample '" + s.id +
                                                                          "' (the filter "
                                                                          "decodes the segmenter's mask)")
                                                : ok();
            if (spec && d.empty) {
                d.filtered = true;
                d.keep = false;
                d.note = "empty GT mask: nothing to prompt with";
            } else if (spec && !decodable) {
                d.failed = true;
                d.why = error_string(decodable.error());
            } else if (spec) {
                image_segmenter& seg = *segs[worker];
                const std::string path = native::path_join(ds.dir, s.image);
                const bool same_image = seg_image[worker] == path;  // consecutive samples often share one
                result<std::string> bytes =
                    same_image ? result<std::string>(std::string()) : native::file_read(path);
                result<rgb_image> im =
                    same_image
                        ? result<rgb_image>(rgb_image{seg_size[worker].width, seg_size[worker].height, {}})
                    : bytes ? image_decode_rgb(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(),
                                               400'000'000)
                            : result<rgb_image>(bytes.error());
                seg_image[worker].clear();
                if (!im) {
                    d.failed = true;
                    error e = im.error();
                    if (e.file.empty()) e.file = path;
                    d.why = "image of sample '" + s.id + "': " + error_string(e);
                } else if (im->width != s.width || im->height != s.height) {
                    d.failed = true;
                    d.why = path + ": image is " + std::to_string(im->width) + "x" +
                            std::to_string(im->height) + " but sample '" + s.id + "' says " +
                            std::to_string(s.width) + "x" + std::to_string(s.height);
                } else if (status st = same_image
                                           ? ok()
                                           : seg.set_image(im->pixels.data(), im->width, im->height, path);
                           !st) {
                    d.failed = true;
                    d.why = error_string(st.error());
                } else {
                    seg_image[worker] = path;
                    seg_size[worker] = {im->width, im->height};
                    mask pred(s.width, s.height);
                    for (size_t k = 0; k < d.boxes.size() && !d.failed; ++k) {
                        seg_request req;
                        req.points = {d.points[k]};
                        req.labels = {1};
                        req.box = d.boxes[k];
                        result<seg_result> sr = seg.segment(req);
                        if (!sr) {
                            d.failed = true;
                            d.why = "segmenter on sample '" + s.id + "': " + error_string(sr.error());
                            break;
                        }
                        if (sr->m.width() != s.width || sr->m.height() != s.height) {
                            d.failed = true;
                            d.why = "segmenter returned a mask of the wrong size for sample '" + s.id + "'";
                            break;
                        }
                        (void)mask_union_into(pred.span(), sr->m.view());
                    }
                    if (!d.failed) {
                        d.filtered = true;
                        d.iou = rle_iou(rle_encode(pred.view()), uni);
                        d.keep = d.iou >= o.min_iou;
                    }
                }
            }
        }
    };
    parallel_for(n, threads, [&](size_t i, unsigned worker) {
        work(i, worker);
        const size_t k = ++done;
        if (!o.quiet) {
            std::lock_guard<std::mutex> lk(progress_mu);
            auto now = std::chrono::steady_clock::now();
            if (now - last > std::chrono::seconds(2)) {
                last = now;
                std::fprintf(stderr, "derive: %zu / %zu samples\n", k, n);
            }
        }
    });

    // Assemble the output lines.
    int64_t failed = 0, empty = 0, dropped = 0, derived_n = 0;
    std::vector<std::string> fail_examples, drop_examples;
    std::string kept_lines, dropped_lines;
    std::vector<size_t> kept;
    for (size_t i = 0; i < n; ++i) {
        sample& s = ds.samples[i];
        const derived& d = res[i];
        if (d.failed) {
            ++failed;
            if (fail_examples.size() < 5) fail_examples.push_back(d.why);
            kept.push_back(i);  // kept unchanged
            continue;
        }
        s.gt_boxes = d.boxes;
        s.gt_points = d.points;
        ojson m840 = ojson::object(), boxes = ojson::array(), points = ojson::array();
        const extent e{s.width, s.height};
        for (const box& b : d.boxes) {
            const box mb = box_original_to_model(b, e);
            boxes.push_back({json_num(mb.x1), json_num(mb.y1), json_num(mb.x2), json_num(mb.y2)});
        }
        for (const point& p : d.points) {
            const point mp = point_original_to_model(p, e);
            points.push_back({json_num(mp.x), json_num(mp.y)});
        }
        m840["boxes"] = boxes;
        m840["points"] = points;
        set_extra(s, "gt_model840", m840);
        if (d.empty)
            ++empty;
        else
            ++derived_n;
        if (d.filtered) {
            ojson f = ojson::object();
            f["segmenter"] = seg_name;
            f["iou"] = d.iou;  // the exact double (shortest round-trip text): compared with min_iou later
            f["min_iou"] = o.min_iou;
            set_extra(s, "gt_filter", f);
        }
        if (!d.keep) {
            ++dropped;
            if (drop_examples.size() < 5)
                drop_examples.push_back("'" + s.id + "' (" +
                                        (d.note.empty() ? "IoU " + ojson(d.iou).dump() : d.note) + ")");
            dropped_lines += sample_to_json(s) + "\n";
            continue;
        }
        kept.push_back(i);
    }

    // Write.
    const bool in_place = o.out.empty() || walk_same(o.out, o.data);
    std::string out_dir = in_place ? o.data : o.out;
    if (in_place) {
        for (size_t i : kept) kept_lines += sample_to_json(ds.samples[i]) + "\n";
        if (status w = native::file_write_atomic(native::path_join(out_dir, "samples.jsonl"), kept_lines);
            !w) {
            print_error(w.error());
            return 1;
        }
    } else {
        native::dataset_writer w;
        native::writer_options wo;
        wo.name =
            std::filesystem::path(std::filesystem::absolute(o.data)).lexically_normal().filename().string();
        wo.source = "derive: " + o.data;
        wo.link_images = !o.copy_images;
        wo.progress = false;
        if (status st = w.open(out_dir, wo); !st) {
            print_error(st.error());
            return 1;
        }
        for (size_t i : kept) {
            sample s = ds.samples[i];
            for (const mask_ref& m : s.gt_masks) {
                if (m.inline_rle) continue;
                result<std::string> b = native::file_read(native::path_join(ds.dir, m.png_path));
                if (b) (void)w.add_file(m.png_path, *b);
            }
            if (!s.gt_heatmap.empty()) {
                result<std::string> b = native::file_read(native::path_join(ds.dir, s.gt_heatmap));
                if (b) (void)w.add_file(s.gt_heatmap, *b);
            }
            const std::string src_image = native::path_join(ds.dir, s.image);
            if (status st = w.add(std::move(s), src_image); !st) {
                print_error(st.error());
                return 1;
            }
        }
        if (status st = w.finish(); !st) {
            print_error(st.error());
            return 1;
        }
    }
    const std::string dropped_path = native::path_join(out_dir, "samples.dropped.jsonl");
    if (dropped > 0) {
        if (status w = native::file_write_atomic(dropped_path, dropped_lines); !w) {
            print_error(w.error());
            return 1;
        }
    }

    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "affordance derive: %s -> %s (%s)\n", o.data.c_str(), out_dir.c_str(),
                 in_place ? "rewritten in place" : "new folder");
    std::fprintf(
        stderr, "  samples %zu: boxes/points derived %lld (%s, %s), empty GT %lld, failed %lld, %.2f s\n", n,
        (long long)derived_n,
        method == point_method::centroid     ? "centroid"
        : border == point_border::background ? "distance-transform peak, outside the image is background"
                                             : "distance-transform peak, image edge not background",
        o.per_mask ? "one per GT mask" : "one for the GT union", (long long)empty, (long long)failed, secs);
    if (spec)
        std::fprintf(stderr, "  filter %s, IoU >= %g: kept %zu, dropped %lld (written to %s)\n",
                     seg_name.c_str(), o.min_iou, kept.size() - size_t(failed), (long long)dropped,
                     dropped > 0 ? dropped_path.c_str() : "-");
    for (const std::string& x : drop_examples) std::fprintf(stderr, "  dropped %s\n", x.c_str());
    if (empty > 0 && !spec)
        std::fprintf(
            stderr,
            "note: %lld sample(s) have an empty GT mask: no box or point (see `affordance validate`)\n",
            (long long)empty);
    if (failed > 0) {
        std::fprintf(stderr, "error: %lld sample(s) could not be derived and were left unchanged:\n",
                     (long long)failed);
        for (const std::string& x : fail_examples) std::fprintf(stderr, "  %s\n", x.c_str());
        std::fprintf(stderr, "fix them (run `affordance validate --data %s`) and run derive again\n",
                     o.data.c_str());
        return 1;
    }
    return 0;
}

}  // namespace

void derive_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<derive_options>();
    CLI::App* c = app.add_subcommand("derive",
                                     "GT boxes and points from GT masks (Seg-Zero recipe), in original "
                                     "pixels and the 840 space; optional segmenter filter");
    c->add_option("--data", o->data, "Dataset folder (samples.jsonl)")->required();
    c->add_option(
        "--point", o->point,
        "Point rule: peak (default: the pixel farthest from the background, the centre of the largest "
        "inscribed circle; always inside the mask) or centroid (may lie outside the mask)");
    c->add_option("--point-border", o->border,
                  "How the peak treats the image edge: background (default: pixels outside the image count "
                  "as background, so a mask touching the edge gets its point away from the edge) or "
                  "image-edge (the old rule: only background pixels inside the image count; a left-half "
                  "mask gets a point on the edge, x = 0)")
        ->check(CLI::IsMember({"background", "image-edge"}));
    c->add_option(
        "--filter-segmenter", o->filter,
        std::string("Seg-Zero filter: keep a sample only if this segmenter, prompted with the box and point, "
                    "reproduces the GT (") +
            native::segmenter_spec_forms + ")");
    c->add_option("--min-iou", o->min_iou,
                  "Filter threshold: keep when IoU >= this (default 0.6, Seg-Zero's)");
    c->add_option("--out", o->out, "Write the result to this folder instead of rewriting --data in place");
    c->add_flag("--per-mask", o->per_mask,
                "One box and point per gt.masks entry instead of one for their union");
    c->add_flag("--copy-images", o->copy_images, "With --out: copy images instead of linking them");
    c->add_option("--threads", o->threads, "Worker threads (default: all cores; a SAM filter runs one)");
    c->add_flag("--quiet", o->quiet, "No progress lines");
    c->callback([o, &exit_code] { exit_code = run_derive(*o); });
}

}  // namespace aff::cli
