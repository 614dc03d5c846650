// derive.cpp - the derive task (tasks/derive.h; `affordance derive` is cli/derive_cmd.cpp): GT boxes and
// points from GT masks, the Seg-Zero data recipe Affordance-R1 trains on (ref:
// docs/reference/affordance-r1.md section 3):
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
#include "io/dataset_io.h"
#include "io/dataset_writer.h"
#include "io/files.h"
#include "tasks/derive.h"
#include "tasks/json_num.h"

namespace aff::tasks {

namespace {

using ojson = nlohmann::ordered_json;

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

// What every worker shares: the options, the dataset, the methods, one segmenter per worker and the
// image each holds, and the per-sample results.
struct derive_ctx {
    const derive_options* o = nullptr;
    const native::dataset* ds = nullptr;
    point_method method = point_method::distance_peak;
    point_border border = point_border::background;
    std::optional<native::segmenter_spec> spec;
    std::vector<std::unique_ptr<image_segmenter>> segs;
    std::vector<std::string> seg_image;  // the image each worker's segmenter holds, and its size
    std::vector<extent> seg_size;
    std::vector<derived> res;
};

// Seg-Zero's filter on one sample: the segmenter prompted with each derived box and point, and the IoU
// of the union of its masks with the GT union.
void derive_filter(derive_ctx& c, const sample& s, const rle& uni, unsigned worker, derived& d) {
    image_segmenter& seg = *c.segs[worker];
    const std::string path = native::path_join(c.ds->dir, s.image);
    const bool same_image = c.seg_image[worker] == path;  // consecutive samples often share one
    result<std::string> bytes = same_image ? result<std::string>(std::string()) : native::file_read(path);
    result<rgb_image> im =
        same_image ? result<rgb_image>(rgb_image{c.seg_size[worker].width, c.seg_size[worker].height, {}})
        : bytes
            ? image_decode_rgb(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), 400'000'000)
            : result<rgb_image>(bytes.error());
    c.seg_image[worker].clear();
    if (!im) {
        d.failed = true;
        error e = im.error();
        if (e.file.empty()) e.file = path;
        d.why = "image of sample '" + s.id + "': " + error_string(e);
    } else if (im->width != s.width || im->height != s.height) {
        d.failed = true;
        d.why = path + ": image is " + std::to_string(im->width) + "x" + std::to_string(im->height) +
                " but sample '" + s.id + "' says " + std::to_string(s.width) + "x" + std::to_string(s.height);
    } else if (status st = same_image ? ok() : seg.set_image(im->pixels.data(), im->width, im->height, path);
               !st) {
        d.failed = true;
        d.why = error_string(st.error());
    } else {
        c.seg_image[worker] = path;
        c.seg_size[worker] = {im->width, im->height};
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
            d.keep = d.iou >= c.o->min_iou;
        }
    }
}

// Boxes and points of one sample (and the filter when asked).
void derive_one(derive_ctx& c, size_t i, unsigned worker) {
    const native::dataset& ds = *c.ds;
    const derive_options& o = *c.o;
    const sample& s = ds.samples[i];
    derived& d = c.res[i];
    result<std::vector<rle>> parts = native::dataset_gt_parts(ds, s);
    if (!parts) {
        d.failed = true;
        d.why = error_string(parts.error());
    } else {
        result<rle> merged = parts->empty() ? result<rle>(rle_empty(s.height, s.width)) : rle_merge(*parts);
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
            result<bool> got = box_and_point(*r, c.method, c.border, b, p);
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
        const bool spec = c.spec.has_value();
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
            derive_filter(c, s, uni, worker, d);
        }
    }
}

// Emits a failure shown as it is (an option value: usage) and returns it.
error fail_usage(progress& p, const std::string& what) {
    p.usage_failure();
    p.emit(progress::kind::error, "error: " + what + "\n");
    return make_error(errc::invalid_argument, what);
}

// The options' methods and the filter's segmenter spec.
status derive_methods(const derive_options& o, derive_ctx& c, progress& p) {
    if (o.point == "peak" || o.point == "distance")
        c.method = point_method::distance_peak;
    else if (o.point == "centroid")
        c.method = point_method::centroid;
    else
        return fail_usage(
            p, "--point must be 'peak' (distance-transform peak, the Seg-Zero recipe) or 'centroid'");
    if (o.border == "background")
        c.border = point_border::background;
    else if (o.border == "image-edge")
        c.border = point_border::image_edge;
    else
        return fail_usage(p, "--point-border must be 'background' (default) or 'image-edge'");
    if (!(o.min_iou >= 0 && o.min_iou <= 1)) return fail_usage(p, "--min-iou must be in 0..1");
    if (!o.filter.empty()) {
        result<native::segmenter_spec> sp = native::segmenter_spec_parse(o.filter);
        if (!sp) {
            p.usage_failure();
            p.error(sp.error());
            return sp.error();
        }
        c.spec = *sp;
    }
    return ok();
}

// The results into the samples: boxes, points, gt_model840 and gt_filter set; the kept samples' indices
// (failed ones unchanged) and the dropped samples' lines.
std::vector<size_t> derive_assemble(const derive_options& o, derive_ctx& c, native::dataset& ds,
                                    derive_report& r, std::string& dropped_lines) {
    std::vector<size_t> kept;
    for (size_t i = 0; i < ds.samples.size(); ++i) {
        sample& s = ds.samples[i];
        const derived& d = c.res[i];
        if (d.failed) {
            ++r.failed;
            if (r.fail_examples.size() < 5) r.fail_examples.push_back(d.why);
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
        for (const point& pt : d.points) {
            const point mp = point_original_to_model(pt, e);
            points.push_back({json_num(mp.x), json_num(mp.y)});
        }
        m840["boxes"] = boxes;
        m840["points"] = points;
        set_extra(s, "gt_model840", m840);
        if (d.empty)
            ++r.empty;
        else
            ++r.derived;
        if (d.filtered) {
            ojson f = ojson::object();
            f["segmenter"] = r.segmenter;
            f["iou"] = d.iou;  // the exact double (shortest round-trip text): compared with min_iou later
            f["min_iou"] = o.min_iou;
            set_extra(s, "gt_filter", f);
        }
        if (!d.keep) {
            ++r.dropped;
            if (r.drop_examples.size() < 5)
                r.drop_examples.push_back("'" + s.id + "' (" +
                                          (d.note.empty() ? "IoU " + ojson(d.iou).dump() : d.note) + ")");
            dropped_lines += sample_to_json(s) + "\n";
            continue;
        }
        kept.push_back(i);
    }
    return kept;
}

// Writes the kept samples in place (samples.jsonl rewritten atomically) or as a new folder.
status derive_write(const derive_options& o, const native::dataset& ds, const std::vector<size_t>& kept,
                    const derive_report& r) {
    if (r.in_place) {
        std::string kept_lines;
        for (size_t i : kept) kept_lines += sample_to_json(ds.samples[i]) + "\n";
        return native::file_write_atomic(native::path_join(r.out_dir, "samples.jsonl"), kept_lines);
    }
    native::dataset_writer w;
    native::writer_options wo;
    wo.name = std::filesystem::path(std::filesystem::absolute(o.data)).lexically_normal().filename().string();
    wo.source = "derive: " + o.data;
    wo.link_images = !o.copy_images;
    wo.progress = false;
    if (status st = w.open(r.out_dir, wo); !st) return st;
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
        if (status st = w.add(std::move(s), src_image); !st) return st;
    }
    return w.finish();
}

}  // namespace

result<derive_report> derive_run(const derive_options& o, progress& p) {
    const auto t0 = std::chrono::steady_clock::now();
    derive_ctx c;
    c.o = &o;
    if (status st = derive_methods(o, c, p); !st) return st.error();
    result<native::dataset> loaded = native::dataset_load(o.data);
    if (!loaded) {
        p.error(loaded.error());
        p.emit(progress::kind::hint,
               "run `affordance validate --data " + o.data + "` for a list of every problem\n");
        return loaded.error();
    }
    native::dataset& ds = *loaded;
    c.ds = &ds;
    const size_t n = ds.samples.size();
    unsigned threads =
        o.threads > 0 ? unsigned(o.threads) : std::max(1u, std::thread::hardware_concurrency());
    if (c.spec && !native::segmenter_parallel_instances(*c.spec)) threads = 1;
    threads = std::min<unsigned>(threads, unsigned(std::max<size_t>(1, n)));

    // One segmenter per worker (created up front: a bad spec or missing model fails before any work).
    derive_report r;
    if (c.spec) {
        for (unsigned k = 0; k < threads; ++k) {
            result<std::unique_ptr<image_segmenter>> sg = native::segmenter_create(*c.spec);
            if (!sg) {
                p.error(sg.error());
                return sg.error();
            }
            c.segs.push_back(std::move(sg.value()));
        }
        r.segmenter = c.segs[0]->name();
    }
    c.res.resize(n);
    c.seg_image.resize(threads);
    c.seg_size.resize(threads);
    std::atomic<size_t> done{0};
    std::mutex progress_mu;
    auto last = std::chrono::steady_clock::now();
    parallel_for(n, threads, [&](size_t i, unsigned worker) {
        derive_one(c, i, worker);
        const size_t k = ++done;
        if (!o.quiet) {
            std::lock_guard<std::mutex> lk(progress_mu);
            auto now = std::chrono::steady_clock::now();
            if (now - last > std::chrono::seconds(2)) {
                last = now;
                p.emit(progress::kind::status,
                       "derive: " + std::to_string(k) + " / " + std::to_string(n) + " samples\n");
            }
        }
    });

    std::string dropped_lines;
    const std::vector<size_t> kept = derive_assemble(o, c, ds, r, dropped_lines);
    r.in_place = o.out.empty() || walk_same(o.out, o.data);
    r.out_dir = r.in_place ? o.data : o.out;
    if (status st = derive_write(o, ds, kept, r); !st) {
        p.error(st.error());
        return st.error();
    }
    r.dropped_path = native::path_join(r.out_dir, "samples.dropped.jsonl");
    if (r.dropped > 0) {
        if (status w = native::file_write_atomic(r.dropped_path, dropped_lines); !w) {
            p.error(w.error());
            return w.error();
        }
    }
    r.samples = n;
    r.kept = kept.size();
    r.filtered = c.spec.has_value();
    r.method_text = c.method == point_method::centroid ? "centroid"
                    : c.border == point_border::background
                        ? "distance-transform peak, outside the image is background"
                        : "distance-transform peak, image edge not background";
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace aff::tasks
