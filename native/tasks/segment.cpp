// segment.cpp - the segment task (tasks/segment.h; `affordance segment` is cli/segment_cmd.cpp): runs a
// segmenter (GrabCut, SAM, SAM 2) on the answer items of a predictions file and writes the masks
// (docs/formats.md, "Segmented predictions"), so that `affordance eval` scores the result directly.
//
// Flow: parse every input line first (bad lines fail the run, or are reported and left out with
// --skip-bad); resume from OUT.partial when a killed run left one; group consecutive lines that share
// an image (one decode and one set_image per group); segment the groups on worker threads (one
// backend instance each, for GrabCut; one instance for SAM); commit the finished lines IN INPUT
// ORDER to OUT.partial, each line written and fsync'ed as it completes; rename OUT.partial to OUT
// at the end.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <unordered_map>

#include "aff/dataset.h"
#include "aff/image.h"
#include "aff/response.h"
#include "aff/rle.h"
#include "aff/segmenter.h"
#include "backends/segmenters.h"
#include "io/dataset_io.h"
#include "io/files.h"
#include "tasks/segment.h"

namespace aff::tasks {

namespace {

using ojson = nlohmann::ordered_json;

error at_line(error e, const std::string& file, int64_t line) {
    e.file = file;
    e.line = line;
    return e;
}

// One line of work: an input line (or, with --gt-prompts and no --pred, a dataset sample).
struct work_line {
    int64_t line_no = 0;  // 0: made from the dataset
    ojson line;           // the input line, rewritten on output
    prediction pred;      // parsed (without its masks)
    bool has_items_key = false, has_coords_key = false;
    coord_space items_space = coord_space::original;
    size_t sample = 0;  // index into the dataset
};

// The result of one line: its output text (one JSON line, with '\n') and what to count.
struct line_result {
    std::string text;
    int items = 0, segmented = 0, clipped = 0, fallbacks = 0, invalid = 0, off_image = 0;
    bool no_answer = false, failed = false;
    std::optional<error> fatal;  // an error that stops the run (without --skip-bad)
};

ojson json_number(double v) {
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9.0e15) return ojson(int64_t(v));
    return ojson(v);
}

ojson rle_json(const rle& r) {
    ojson o;
    o["size"] = {r.height, r.width};
    o["counts"] = rle_to_string(r);
    return o;
}

// An answer item (engine type) from a prediction's `items` entry.
answer_item item_from_prediction(const prediction_item& it) {
    answer_item a;
    a.has_bbox = a.bbox_ok = it.bbox.has_value();
    if (it.bbox) a.bbox = *it.bbox;
    a.has_point = a.point_ok = it.point.has_value();
    if (it.point) a.point = *it.point;
    a.has_affordance = a.affordance_ok = !it.affordance.empty();
    a.affordance = it.affordance;
    return a;
}

// The text of a coordinate that JSON cannot hold as a number ("inf", "-inf", "nan").
std::string nonfinite_text(double v) {
    return std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
}

// The item as written to OUT: mapped to original pixels (not clipped; `clipped` tells). A box or point
// with a non-finite coordinate (a huge or infinite number in the answer, or one the 840 -> original
// mapping overflowed) is not written as numbers: JSON has none for it, and a null would make every
// reader reject the line. It goes into `invalid` (why, with the values as text) and the item keeps its
// other fields; `why` gets the reason.
ojson item_json(const answer_item& a, coord_space space, extent img, std::string* why) {
    ojson o = ojson::object();
    std::vector<std::string> bad;
    auto finite_all = [](std::initializer_list<double> v) {
        for (double x : v)
            if (!std::isfinite(x)) return false;
        return true;
    };
    auto as_text = [&](std::initializer_list<double> v) {
        ojson arr = ojson::array();
        for (double x : v) arr.push_back(std::isfinite(x) ? json_number(x) : ojson(nonfinite_text(x)));
        return arr.dump();
    };
    const char* mapped = space == coord_space::model840 ? " after mapping from the 840 space" : "";
    if (a.bbox_ok) {
        box b = space == coord_space::model840 ? box_model_to_original(a.bbox, img) : a.bbox;
        if (finite_all({b.x1, b.y1, b.x2, b.y2}))
            o["bbox_2d"] = {json_number(b.x1), json_number(b.y1), json_number(b.x2), json_number(b.y2)};
        else
            bad.push_back("bbox_2d " + as_text({b.x1, b.y1, b.x2, b.y2}) + " has a non-finite coordinate" +
                          mapped);
    }
    if (a.point_ok) {
        point p = space == coord_space::model840 ? point_model_to_original(a.point, img) : a.point;
        if (finite_all({p.x, p.y}))
            o["point_2d"] = {json_number(p.x), json_number(p.y)};
        else
            bad.push_back("point_2d " + as_text({p.x, p.y}) + " has a non-finite coordinate" + mapped);
    }
    if (!bad.empty()) {
        std::string w;
        for (const std::string& b : bad) w += (w.empty() ? "" : "; ") + b;
        o["invalid"] = w + ": not segmented (empty mask)";
        if (why) *why = w;
    }
    if (a.affordance_ok) o["affordance"] = a.affordance;
    if (!a.extra_json.empty()) {
        ojson extra = ojson::parse(a.extra_json, nullptr, false);
        if (extra.is_object())
            for (auto it = extra.begin(); it != extra.end(); ++it)
                if (!o.contains(it.key())) o[it.key()] = it.value();
    }
    return o;
}

// Parses one predictions line. The masks are dropped (they are replaced) before the engine's
// parser sees the line, so stale or broken input masks do not stop a re-segmentation.
result<work_line> parse_line(std::string_view text, int64_t line_no) {
    work_line w;
    w.line_no = line_no;
    w.line = ojson::parse(text, nullptr, false);
    if (w.line.is_discarded()) {
        result<prediction> p = prediction_parse(text);  // for the column of the syntax error
        if (!p) return p.error();
        return make_error(errc::parse_error, "not a JSON line");
    }
    if (!w.line.is_object()) return make_error(errc::wrong_type, "a prediction line must be a JSON object");
    ojson copy = w.line;
    copy.erase("masks");
    result<prediction> p = prediction_parse(copy.dump());
    if (!p) {
        error e = p.error();
        e.column = -1;  // the column would be of the re-serialised text
        return e;
    }
    w.pred = std::move(p.value());
    w.has_items_key = w.line.contains("items") && !w.line["items"].is_null();
    w.has_coords_key = w.line.contains("coords") && !w.line["coords"].is_null();
    w.items_space = w.pred.coords;
    if (auto ic = w.line.find("items_coords"); ic != w.line.end() && !ic->is_null()) {
        if (!ic->is_string())
            return make_error(errc::wrong_type, "must be \"original\" or \"model840\"", "items_coords");
        const std::string v = ic->get<std::string>();
        if (v == "original")
            w.items_space = coord_space::original;
        else if (v == "model840")
            w.items_space = coord_space::model840;
        else
            return make_error(errc::wrong_type,
                              "unknown coordinate space '" + v + "': use original or model840",
                              "items_coords");
    }
    return w;
}

// The worker's state: its backend and the image it holds.
struct worker_state {
    std::unique_ptr<image_segmenter> seg;
    std::string image_key;
    extent image_size;
};

struct run_context {
    const segment_options* o = nullptr;
    const native::dataset* ds = nullptr;
    std::string seg_name;
    const char* prompts = "answer";
    progress* p = nullptr;
};

// Segments one line; the worker's image is already set when `image_ok`. Over 120 lines: moved unchanged
// from the command (the byte-identical output was the point of this step); its parts (the items and their
// space, the prompts, the masks, the output line) become functions next.
line_result segment_line(const run_context& ctx, worker_state& ws, const work_line& w,
                         const std::optional<error>& image_error) {
    const segment_options& o = *ctx.o;
    const sample& s = ctx.ds->samples[w.sample];
    const extent img{s.width, s.height};
    line_result r;
    std::vector<std::string> notes;
    const std::string where =
        w.line_no > 0 ? o.pred + ":" + std::to_string(w.line_no) : "sample '" + s.id + "'";

    // The answer items and their space.
    std::vector<answer_item> items;
    coord_space space = coord_space::original;
    if (o.gt_prompts) {
        const size_t n = std::max(s.gt_boxes.size(), s.gt_points.size());
        for (size_t i = 0; i < n; ++i) {
            answer_item a;
            if (i < s.gt_boxes.size()) {
                a.has_bbox = a.bbox_ok = true;
                a.bbox = s.gt_boxes[i];
            }
            if (i < s.gt_points.size()) {
                a.has_point = a.point_ok = true;
                a.point = s.gt_points[i];
            }
            if (!s.affordance.empty()) {
                a.has_affordance = a.affordance_ok = true;
                a.affordance = s.affordance;
            }
            items.push_back(std::move(a));
        }
        if (items.empty())
            notes.push_back(
                "the sample has no GT boxes or points (run `affordance derive` first): empty "
                "prediction");
    } else if (w.has_items_key) {
        const ojson& in_items = w.line["items"];
        for (size_t k = 0; k < w.pred.items.size(); ++k) {
            answer_item a = item_from_prediction(w.pred.items[k]);
            // unknown keys of the input item are kept (an earlier run's `invalid`, ...)
            if (k < in_items.size() && in_items[k].is_object()) {
                ojson extra = ojson::object();
                for (auto it = in_items[k].begin(); it != in_items[k].end(); ++it)
                    if (it.key() != "bbox_2d" && it.key() != "point_2d" && it.key() != "affordance")
                        extra[it.key()] = it.value();
                if (!extra.empty()) a.extra_json = extra.dump();
            }
            items.push_back(std::move(a));
        }
        space = w.items_space;
        if (items.empty()) notes.push_back("'items' is empty: empty prediction");
    } else if (w.pred.response) {
        response resp = response_parse(*w.pred.response);
        space = w.has_coords_key ? w.pred.coords : coord_space::model840;
        if (resp.answer.state == block_state::none) {
            notes.push_back("no parseable answer: the response has no <answer> block; empty prediction");
        } else if (!resp.parsed.json_ok) {
            notes.push_back("no parseable answer: " + resp.parsed.diagnostic.message + "; empty prediction");
        } else {
            items = resp.parsed.items;
            if (items.empty())
                notes.push_back("no parseable answer: the answer holds no items; empty prediction");
        }
        r.no_answer = items.empty();
    } else {
        notes.push_back("the line has neither 'items' nor 'response': empty prediction");
        r.no_answer = true;
    }

    ojson line = w.line;
    for (const char* k : {"error", "segment_notes"}) line.erase(k);
    ojson items_out = ojson::array(), item_masks = ojson::array(), scores = ojson::array(),
          clipped = ojson::array();
    std::vector<rle> parts;
    std::optional<error> failure;
    if (!items.empty() && image_error) failure = image_error;
    for (size_t i = 0; i < items.size() && !failure; ++i) {
        const answer_item& a = items[i];
        std::string invalid_why;
        items_out.push_back(item_json(a, space, img, &invalid_why));
        bool was_clipped = false;
        std::optional<seg_request> req = seg_request_from_item(a, space, img, &was_clipped);
        ++r.items;
        if (!invalid_why.empty()) {
            ++r.invalid;
            item_masks.push_back(rle_json(rle_empty(img.height, img.width)));
            scores.push_back({{"candidates", ojson::array()}, {"chosen", -1}});
            clipped.push_back(false);
            notes.push_back("item " + std::to_string(i) + ": invalid: " + invalid_why +
                            ": not segmented (empty mask)");
            continue;
        }
        // A box with no pixel inside the image gets no mask: clipping would turn it into a strip along
        // the edge (or a corner pixel) that the answer never meant.
        if (req) {
            const box ub = space == coord_space::model840 ? box_model_to_original(a.bbox, img) : a.bbox;
            if (ub.x2 < 0 || ub.y2 < 0 || ub.x1 > img.width - 1.0 || ub.y1 > img.height - 1.0) {
                ++r.off_image;
                item_masks.push_back(rle_json(rle_empty(img.height, img.width)));
                scores.push_back({{"candidates", ojson::array()}, {"chosen", -1}});
                clipped.push_back(false);
                notes.push_back(
                    "item " + std::to_string(i) + ": the box " + items_out.back()["bbox_2d"].dump() +
                    " has no pixel inside the " + std::to_string(img.width) + "x" +
                    std::to_string(img.height) +
                    " image: not segmented (empty mask). This is what wrong coordinates look like: "
                    "840-space boxes read as original pixels or the reverse; check the line's "
                    "'coords' (or 'items_coords')");
                continue;
            }
        }
        if (!req) {
            item_masks.push_back(rle_json(rle_empty(img.height, img.width)));
            scores.push_back({{"candidates", ojson::array()}, {"chosen", -1}});
            clipped.push_back(false);
            notes.push_back("item " + std::to_string(i) +
                            ": no valid bbox_2d or point_2d: not segmented (empty mask)");
            continue;
        }
        if (const box& b = *req->box;
            !std::isfinite(b.x1 + b.y1 + b.x2 + b.y2 + req->points[0].x + req->points[0].y) || b.x1 > b.x2 ||
            b.y1 > b.y2) {
            item_masks.push_back(rle_json(rle_empty(img.height, img.width)));
            scores.push_back({{"candidates", ojson::array()}, {"chosen", -1}});
            clipped.push_back(was_clipped);
            notes.push_back("item " + std::to_string(i) +
                            ": inverted box (x1 > x2 or y1 > y2) or a non-finite coordinate: " +
                            "not segmented (empty mask)");
            continue;
        }
        result<seg_result> sr = ws.seg->segment(*req);
        if (!sr) {
            failure = sr.error();
            break;
        }
        ++r.segmented;
        if (was_clipped) {
            ++r.clipped;
            notes.push_back("item " + std::to_string(i) + ": the prompt lay partly outside the " +
                            std::to_string(img.width) + "x" + std::to_string(img.height) +
                            " image and was clipped into it");
        }
        const std::string seg_note = native::segmenter_last_note(*ws.seg);
        if (!seg_note.empty()) {
            ++r.fallbacks;
            notes.push_back("item " + std::to_string(i) + ": " + seg_note);
        }
        if (sr->m.size() != img) {
            failure = make_error(errc::size_mismatch,
                                 "the segmenter returned a " + std::to_string(sr->m.width()) + "x" +
                                     std::to_string(sr->m.height()) + " mask for a " +
                                     std::to_string(img.width) + "x" + std::to_string(img.height) + " image");
            break;
        }
        rle m = rle_encode(sr->m.view());
        item_masks.push_back(rle_json(m));
        ojson cand = ojson::array();
        for (float v : sr->scores) cand.push_back(double(v));
        scores.push_back({{"candidates", cand}, {"chosen", sr->chosen}});
        clipped.push_back(was_clipped);
        parts.push_back(std::move(m));
    }

    if (failure) {
        error e = *failure;
        if (e.file.empty() && w.line_no > 0)
            e = at_line(e, o.pred, w.line_no);
        else if (w.line_no > 0)
            e.message = "(" + where + ") " + e.message;
        // An image the segmenter cannot take (missing, corrupt, too large) is reported and skipped, never
        // fatal: the line is kept as an empty prediction that names its error, and the run goes on
        // (exit 1 at the end unless --skip-bad).
        r.failed = true;
        line["items"] = ojson::array();
        line["items_coords"] = "original";
        line["item_masks"] = ojson::array();
        line["masks"] = ojson::array();
        line["scores"] = ojson::array();
        line["segmenter"] = ctx.seg_name;
        line["prompts"] = ctx.prompts;
        line["clipped"] = ojson::array();
        line["error"] = {{"code", errc_name(e.code)}, {"message", error_string(e)}};
        r.text = line.dump() + "\n";
        ctx.p->skipped(e);
        return r;
    }

    ojson masks = ojson::array();
    if (!parts.empty()) {
        result<rle> u = rle_merge(parts);
        assert(u.has_value());  // the parts have the image's size, checked above
        masks.push_back(rle_json(*u));
    }
    line["items"] = items_out;
    line["items_coords"] = "original";
    line["item_masks"] = item_masks;
    line["masks"] = masks;
    line["scores"] = scores;
    line["segmenter"] = ctx.seg_name;
    line["prompts"] = ctx.prompts;
    line["clipped"] = clipped;
    if (!notes.empty()) line["segment_notes"] = notes;
    r.text = line.dump() + "\n";
    return r;
}

// Reads the image of a sample, decodes it, checks its size and gives it to the backend.
std::optional<error> prepare_image(const run_context& ctx, worker_state& ws, const work_line& w) {
    const sample& s = ctx.ds->samples[w.sample];
    const std::string path = native::path_join(ctx.ds->dir, s.image);
    if (ws.image_key == path) return std::nullopt;
    ws.image_key.clear();
    const std::string where = w.line_no > 0 ? " (" + ctx.o->pred + ":" + std::to_string(w.line_no) + ")" : "";
    result<std::string> bytes = native::file_read(path);
    if (!bytes) {
        error e = bytes.error();
        e.message = "the image of sample '" + s.id + "'" + where + " cannot be read: " + e.message +
                    "; check the sample's 'image' path (relative to --data)";
        return e;
    }
    result<rgb_image> im =
        image_decode_rgb(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), 400'000'000);
    if (!im) {
        error e = im.error();
        e.file = path;
        e.line = 0;
        e.message = "the image of sample '" + s.id + "'" + where + " cannot be decoded: " + e.message;
        return e;
    }
    if (im->width != s.width || im->height != s.height) {
        error e = make_error(errc::size_mismatch,
                             "the image of sample '" + s.id + "'" + where + " is " +
                                 std::to_string(im->width) + "x" + std::to_string(im->height) +
                                 " but the sample says " + std::to_string(s.width) + "x" +
                                 std::to_string(s.height) + ": fix its width/height in samples.jsonl");
        e.file = path;
        return e;
    }
    status st = ws.seg->set_image(im->pixels.data(), im->width, im->height, path);
    if (!st) {
        error e = st.error();
        if (e.file.empty()) e.file = path;
        return e;
    }
    ws.image_key = path;
    ws.image_size = {im->width, im->height};
    return std::nullopt;
}

// The partial output: lines committed so far, appended and fsync'ed one by one.
class partial_file {
  public:
    ~partial_file() {
        if (fd_ >= 0) ::close(fd_);
    }
    status open(const std::string& path, int64_t keep_bytes) {
        path_ = path;
        fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
        if (fd_ < 0) return sys_error("cannot create");
        if (::ftruncate(fd_, off_t(keep_bytes)) != 0 || ::lseek(fd_, off_t(keep_bytes), SEEK_SET) < 0)
            return sys_error("cannot truncate");
        return ok();
    }
    status append(std::string_view text) {
        const char* p = text.data();
        size_t left = text.size();
        while (left > 0) {
            ssize_t n = ::write(fd_, p, left);
            if (n < 0) {
                if (errno == EINTR) continue;
                return sys_error("write failed");
            }
            p += n;
            left -= size_t(n);
        }
        if (::fsync(fd_) != 0) return sys_error("fsync failed");
        return ok();
    }
    // fsync, close, rename into place, fsync the folder.
    status finish(const std::string& out) {
        if (::fsync(fd_) != 0) return sys_error("fsync failed");
        ::close(fd_);
        fd_ = -1;
        if (std::rename(path_.c_str(), out.c_str()) != 0) {
            error e = make_error(errc::io_error, std::string("cannot rename ") + path_ +
                                                     " into place: " + std::strerror(errno));
            e.file = out;
            return e;
        }
        std::string dir = std::filesystem::path(out).parent_path().string();
        if (dir.empty()) dir = ".";
        int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (dfd >= 0) {
            ::fsync(dfd);
            ::close(dfd);
        }
        return ok();
    }

  private:
    error sys_error(const char* what) const {
        error e = make_error(errc::io_error, std::string(what) + ": " + std::strerror(errno));
        e.file = path_;
        return e;
    }
    std::string path_;
    int fd_ = -1;
};

// The fields `segment` writes (over any the input had).
bool is_output_field(const std::string& k) {
    for (const char* f : {"masks", "items", "items_coords", "item_masks", "scores", "segmenter", "prompts",
                          "clipped", "segment_notes", "error"})
        if (k == f) return true;
    return false;
}

// How many leading lines of an earlier run's OUT.partial can be kept: each must be a complete
// (newline-terminated) JSON line for the same id, segmenter and prompts as the work line at its
// position, and carry that input line's other fields unchanged. A torn last line is dropped. Returns the
// count and the bytes they take.
result<std::pair<size_t, int64_t>> resume_prefix(const std::string& path, const std::vector<work_line>& work,
                                                 const run_context& ctx) {
    result<std::string> text = native::file_read(path);
    if (!text) return text.error();
    size_t done = 0, pos = 0;
    while (pos < text->size()) {
        const size_t nl = text->find('\n', pos);
        if (nl == std::string::npos) break;  // torn: the run was killed mid-write
        const std::string_view l(text->data() + pos, nl - pos);
        ojson j = ojson::parse(l, nullptr, false);
        if (j.is_discarded() || !j.is_object()) break;
        auto mismatch = [&](const std::string& what) {
            error e = make_error(errc::invalid_argument,
                                 "line " + std::to_string(done + 1) + " of this unfinished output " + what +
                                     ": it was written by another run; pass --restart to discard it, or "
                                     "rerun with that run's options");
            e.file = path;
            return e;
        };
        if (done >= work.size()) return mismatch("has more lines than the input");
        const ojson& id = j.contains("id") ? j["id"] : ojson();
        const std::string id_text = id.is_string() ? id.get<std::string>() : id.dump();
        if (id_text != work[done].pred.id)
            return mismatch("is for id '" + id_text + "', not '" + work[done].pred.id + "'");
        if (j.value("segmenter", std::string()) != ctx.seg_name)
            return mismatch("was segmented with '" + j.value("segmenter", std::string()) + "', not '" +
                            ctx.seg_name + "'");
        if (j.value("prompts", std::string()) != ctx.prompts)
            return mismatch("used prompts '" + j.value("prompts", std::string()) + "', not '" + ctx.prompts +
                            "'");
        for (auto it = work[done].line.begin(); it != work[done].line.end(); ++it) {
            if (is_output_field(it.key())) continue;
            if (!j.contains(it.key()) || j[it.key()] != it.value())
                return mismatch("differs from its input line in field '" + it.key() + "'");
        }
        ++done;
        pos = nl + 1;
    }
    return std::make_pair(done, int64_t(pos));
}

// Emits the error and returns it.
error fail(progress& p, const error& e) {
    p.error(e);
    return e;
}

// Step 1: every input line, parsed and checked before any work (or, with --gt-prompts and no --pred,
// every sample of the dataset).
result<std::vector<work_line>> segment_read_work(const segment_options& o, const native::dataset& ds,
                                                 progress& p, int64_t& skipped_lines) {
    std::vector<work_line> work;
    if (o.pred.empty()) {  // --gt-prompts over the whole dataset
        for (size_t i = 0; i < ds.samples.size(); ++i) {
            work_line w;
            w.line["id"] = ds.samples[i].id;
            w.pred.id = ds.samples[i].id;
            w.sample = i;
            work.push_back(std::move(w));
        }
        return work;
    }
    result<std::string> text = native::file_read(o.pred);
    if (!text) return fail(p, text.error());
    std::unordered_map<std::string, int64_t> seen;
    std::optional<error> failure;
    native::for_each_line(*text, [&](int64_t n, std::string_view l) {
        result<work_line> w = parse_line(l, n);
        std::optional<error> bad;
        if (!w) {
            bad = at_line(w.error(), o.pred, n);
        } else if (auto it = ds.index.find(w->pred.id); it == ds.index.end()) {
            bad = at_line(make_error(errc::unknown_id,
                                     "sample id '" + w->pred.id + "' is not in the dataset " + o.data +
                                         " (wrong --data?)",
                                     "id"),
                          o.pred, n);
        } else if (auto d = seen.find(w->pred.id); d != seen.end()) {
            bad =
                at_line(make_error(errc::duplicate_id,
                                   "id '" + w->pred.id + "' was already given on line " +
                                       std::to_string(d->second) + " (the first one is kept with --skip-bad)",
                                   "id"),
                        o.pred, n);
        } else {
            w->sample = it->second;
            seen.emplace(w->pred.id, n);
            work.push_back(std::move(w.value()));
            return true;
        }
        if (!o.skip_bad) {
            failure = bad;
            return false;
        }
        p.skipped(*bad);
        ++skipped_lines;
        return true;
    });
    if (failure) {
        p.error(*failure);
        p.emit(progress::kind::hint,
               "fix the line, or pass --skip-bad to report bad lines and go on (they are left out of the "
               "output)\n");
        return *failure;
    }
    return work;
}

// Nothing to segment, or nothing to prompt with: say so before any work.
status segment_check_work(const segment_options& o, const native::dataset& ds,
                          const std::vector<work_line>& work, progress& p) {
    if (work.empty()) {
        const std::string what = o.pred.empty() ? "the dataset " + o.data + " has no samples"
                                                : "no line of " + o.pred + " is left to segment";
        if (!o.allow_empty) {
            p.emit(progress::kind::error, "error: " + what + "\n");
            p.emit(progress::kind::hint,
                   "check --data and --pred (pass --allow-empty to write an empty output)\n");
            return make_error(errc::invalid_argument, what);
        }
        p.emit(progress::kind::warning, "warning: " + what + "\n");
    }
    if (o.gt_prompts && !work.empty()) {
        bool any = false;
        for (const work_line& w : work) {
            const sample& s = ds.samples[w.sample];
            any = any || !s.gt_boxes.empty() || !s.gt_points.empty();
        }
        if (!any) {
            const std::string what = "--gt-prompts: no GT boxes or points in " + o.data +
                                     ": run `affordance derive --data " + o.data +
                                     "` first (it derives them from the GT masks)";
            p.emit(progress::kind::error, "error: " + what + "\n");
            return make_error(errc::invalid_argument, what);
        }
    }
    return ok();
}

// Step 3: resume from OUT.partial (the lines already committed and their bytes), creating OUT's folder.
result<std::pair<size_t, int64_t>> segment_resume(const segment_options& o,
                                                  const std::vector<work_line>& work, const run_context& ctx,
                                                  progress& p) {
    const std::string partial_path = o.out + ".partial";
    const std::string dir = std::filesystem::path(o.out).parent_path().string();
    if (!dir.empty() && !native::dir_exists(dir)) {
        status md = native::make_dirs(dir);
        if (!md) return fail(p, md.error());
    }
    if (o.restart || !native::file_exists(partial_path)) return std::pair<size_t, int64_t>{0, 0};
    result<std::pair<size_t, int64_t>> rp = resume_prefix(partial_path, work, ctx);
    if (!rp) return fail(p, rp.error());
    char buf[64];
    std::snprintf(buf, sizeof buf, "%zu of %zu", rp->first, work.size());
    p.emit(progress::kind::note,
           std::string("resuming: ") + buf + " lines are already in " + partial_path + "\n");
    return rp;
}

}  // namespace

// Steps 4-5 stay in one function: the worker threads, the in-order commit and the progress line share
// the counters, the queue and the stop flag (splitting it would pass a dozen references around).
result<segment_report> segment_run(const segment_options& o, progress& p) {
    const auto t0 = std::chrono::steady_clock::now();
    result<native::segmenter_spec> spec = native::segmenter_spec_parse(o.spec);
    if (!spec) {
        p.usage_failure();
        return fail(p, spec.error());
    }
    if (o.pred.empty() && !o.gt_prompts) {
        p.usage_failure();
        const std::string what = "--pred is required (it may be left out only with --gt-prompts)";
        p.emit(progress::kind::error, "error: " + what + "\n");
        return make_error(errc::invalid_argument, what);
    }
    if (!o.cache.empty() && spec->kind == native::segmenter_kind::grabcut)
        p.emit(progress::kind::note, "note: --cache is ignored: GrabCut has no image embeddings to cache\n");

    native::load_options lo;
    lo.skip_bad = o.skip_bad;
    result<native::dataset> ds = native::dataset_load(o.data, lo);
    if (!ds) {
        fail(p, ds.error());
        p.load_hint(ds.error());
        return ds.error();
    }
    for (const error& e : ds->report.problems) p.skipped(e);

    segment_report rep;
    result<std::vector<work_line>> work_r = segment_read_work(o, *ds, p, rep.skipped_lines);
    if (!work_r) return work_r.error();
    const std::vector<work_line>& work = *work_r;
    if (status st = segment_check_work(o, *ds, work, p); !st) return st.error();

    // 2. The backends.
    native::segmenter_options so;
    so.cache_dir = o.cache;
    so.cuda = o.cuda;
    const bool parallel = native::segmenter_parallel_instances(*spec);
    const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    unsigned n_workers = parallel ? (o.threads > 0 ? unsigned(o.threads) : hw) : 1;
    if (!parallel) so.threads = o.threads;
    std::vector<worker_state> workers;
    {
        result<std::unique_ptr<image_segmenter>> first = native::segmenter_create(*spec, so);
        if (!first) {
            if (first.error().code == errc::invalid_argument) p.usage_failure();
            return fail(p, first.error());
        }
        workers.emplace_back();
        workers.back().seg = std::move(first.value());
    }
    run_context ctx;
    ctx.o = &o;
    ctx.ds = &ds.value();
    ctx.seg_name = workers[0].seg->name();
    ctx.prompts = o.gt_prompts ? "gt" : "answer";
    ctx.p = &p;

    // 3. Resume.
    const std::string partial_path = o.out + ".partial";
    result<std::pair<size_t, int64_t>> rp = segment_resume(o, work, ctx, p);
    if (!rp) return rp.error();
    const size_t start = rp->first;
    partial_file partial;
    if (status st = partial.open(partial_path, rp->second); !st) return fail(p, st.error());

    // 4. Groups of consecutive lines on one image.
    std::vector<std::pair<size_t, size_t>> groups;  // [begin, end) into work
    for (size_t i = start; i < work.size();) {
        size_t j = i + 1;
        const std::string& im = ds->samples[work[i].sample].image;
        while (j < work.size() && ds->samples[work[j].sample].image == im) ++j;
        groups.emplace_back(i, j);
        i = j;
    }
    n_workers = unsigned(std::min<size_t>(n_workers, std::max<size_t>(1, groups.size())));
    while (workers.size() < n_workers) {
        result<std::unique_ptr<image_segmenter>> s = native::segmenter_create(*spec, so);
        if (!s) return fail(p, s.error());
        workers.emplace_back();
        workers.back().seg = std::move(s.value());
    }

    // 5. Workers segment groups; this thread commits them in order.
    std::vector<std::optional<std::vector<line_result>>> done(groups.size());
    std::mutex mu;
    std::condition_variable cv;
    std::atomic<size_t> next{0};
    std::atomic<bool> stop{false};
    auto worker_fn = [&](worker_state& ws) {
        for (size_t g; !stop && (g = next.fetch_add(1)) < groups.size();) {
            std::vector<line_result> res;
            bool fatal = false;
            for (size_t i = groups[g].first; i < groups[g].second && !fatal; ++i) {
                // An exception (std::bad_alloc on an image too large for this machine, ...) stops the run
                // with an error naming the line; the lines before it stay committed in OUT.partial.
                std::string thrown;
                try {
                    std::optional<error> img_err = prepare_image(ctx, ws, work[i]);
                    res.push_back(segment_line(ctx, ws, work[i], img_err));
                } catch (const std::bad_alloc&) {
                    thrown = "out of memory (std::bad_alloc)";
                } catch (const std::exception& e) {
                    thrown = std::string("internal error: ") + e.what();
                }
                if (!thrown.empty()) {
                    line_result lr;
                    error e = make_error(errc::io_error, "sample '" + work[i].pred.id + "': " + thrown);
                    if (work[i].line_no > 0) e = at_line(e, o.pred, work[i].line_no);
                    lr.fatal = e;
                    res.push_back(std::move(lr));
                }
                fatal = res.back().fatal.has_value();
            }
            if (fatal) stop = true;
            {
                std::lock_guard<std::mutex> lk(mu);
                done[g] = std::move(res);
            }
            cv.notify_all();
        }
    };
    std::vector<std::thread> pool;
    for (size_t k = 1; k < workers.size(); ++k) pool.emplace_back(worker_fn, std::ref(workers[k]));
    std::thread own(worker_fn, std::ref(workers[0]));  // this thread commits while worker 0 runs

    const bool tty = p.live();
    const size_t total = work.size();
    size_t committed = start;
    std::optional<error> fatal;
    auto last_print = std::chrono::steady_clock::now() - std::chrono::seconds(10);
    const auto t_work = std::chrono::steady_clock::now();
    auto show_progress = [&](bool final_line) {
        const auto now = std::chrono::steady_clock::now();
        if (o.quiet || (!final_line && now - last_print < std::chrono::milliseconds(tty ? 200 : 2000)))
            return;
        last_print = now;
        const double secs = std::chrono::duration<double>(now - t_work).count();
        const double rate = secs > 0 ? double(committed - start) / secs : 0.0;
        const double eta = rate > 0 ? double(total - committed) / rate : 0.0;
        char buf[256];
        std::snprintf(buf, sizeof buf, "%ssegment: %zu/%zu lines (%.0f%%), %.1f lines/s, ETA %.0f s%s",
                      tty ? "\r" : "", committed, total,
                      total ? 100.0 * double(committed) / double(total) : 100.0, rate, eta,
                      tty && !final_line ? "" : "\n");
        p.emit(progress::kind::status, buf);
    };
    for (size_t g = 0; g < groups.size() && !fatal; ++g) {
        std::vector<line_result> res;
        {
            std::unique_lock<std::mutex> lk(mu);
            cv.wait(lk, [&] { return done[g].has_value(); });
            res = std::move(*done[g]);
            done[g].reset();
        }
        for (line_result& r : res) {
            if (r.fatal) {
                fatal = r.fatal;
                break;
            }
            if (status st = partial.append(r.text); !st) {
                fatal = st.error();
                break;
            }
            ++committed;
            rep.items += r.items;
            rep.segmented += r.segmented;
            rep.clipped += r.clipped;
            rep.fallbacks += r.fallbacks;
            rep.invalid += r.invalid;
            rep.off_image += r.off_image;
            rep.no_answer += r.no_answer;
            rep.failed += r.failed;
        }
        if (fatal) stop = true;
        show_progress(false);
    }
    own.join();
    for (std::thread& t : pool) t.join();
    if (fatal) {
        if (tty && !o.quiet) p.emit(progress::kind::status, "\n");
        p.error(*fatal);
        p.emit(progress::kind::hint,
               std::to_string(committed) + " line(s) are kept in " + partial_path +
                   ": rerun to resume from there (add --skip-bad to write failing samples as empty "
                   "predictions with an 'error' field)\n");
        return *fatal;
    }
    show_progress(true);
    if (status st = partial.finish(o.out); !st) return fail(p, st.error());
    rep.lines = total;
    rep.resumed = start;
    rep.segmenter = ctx.seg_name;
    rep.prompts = ctx.prompts;
    rep.workers = unsigned(workers.size());
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
}

}  // namespace aff::tasks
