// session.cpp - see session.h. JSON of the review API (docs/review.md) is read with nlohmann without
// exceptions (parse(..., false) and typed checks before every access): a bad answer becomes a message.
#include "studio/session.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>

#include "aff/dataset.h"
#include "aff/overlay.h"

namespace aff::studio {

using json = nlohmann::json;

namespace {

bool json_parse(const std::string& text, json& out) {
    out = json::parse(text, nullptr, false);
    return !out.is_discarded();
}
const json* field(const json& j, const char* key) {
    if (!j.is_object()) return nullptr;
    auto it = j.find(key);
    return it == j.end() ? nullptr : &*it;
}
std::string str_field(const json& j, const char* key, const std::string& def = {}) {
    const json* v = field(j, key);
    return v && v->is_string() ? v->get<std::string>() : def;
}
double num_field(const json& j, const char* key, double def) {
    const json* v = field(j, key);
    return v && v->is_number() ? v->get<double>() : def;
}
bool numbers(const json* v, size_t n, double* out) {
    if (!v || !v->is_array() || v->size() != n) return false;
    for (size_t i = 0; i < n; ++i) {
        if (!(*v)[i].is_number()) return false;
        out[i] = (*v)[i].get<double>();
    }
    return true;
}
std::optional<rle> rle_field(const json* v) {
    if (!v || !v->is_object()) return std::nullopt;
    auto r = rle_parse_json(v->dump());
    if (!r) return std::nullopt;
    return std::move(r.value());
}
// The message of an API error body, or a transport error, for the user.
std::string response_error(const http_response& r, const std::string& what) {
    std::string msg = what + ": ";
    if (r.status == 0) return msg + (r.error.empty() ? "no answer from the review server" : r.error) +
                             " (is `affordance review` still running?)";
    json j;
    if (json_parse(r.body, j)) {
        const json* e = field(j, "error");
        if (e && e->is_object()) return msg + str_field(*e, "message", "error") + " [" + str_field(*e, "code") + "]";
    }
    return msg + "HTTP " + std::to_string(r.status);
}
int64_t epoch_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
}
bool same_target(const target_state& a, const target_state& b) {
    return a.v == b.v && a.note == b.note && a.mask == b.mask && (!a.mask || a.mask_source == b.mask_source);
}
template <class F>
auto guard(const std::shared_ptr<bool>& alive, F f) {
    std::weak_ptr<bool> w = alive;
    return [w, f](auto&&... args) {
        if (auto p = w.lock(); p && *p) f(std::forward<decltype(args)>(args)...);
    };
}

}  // namespace

const char* tool_name(tool t) {
    switch (t) {
        case tool::view: return "view";
        case tool::sam: return "sam";
        case tool::brush: return "brush";
        case tool::eraser: return "eraser";
    }
    return "view";
}

std::string url_encode(const std::string& s) {
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (unsigned char c : s) {
        if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
            out += char(c);
        } else {
            out += '%';
            out += hex[c >> 4];
            out += hex[c & 15];
        }
    }
    return out;
}

std::string format_number(double v, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

session::session(host& h, session_options opt) : host_(h), opt_(std::move(opt)), alive_(std::make_shared<bool>(true)) {
    frame_ms_.reserve(120);
    load_info();
    load_rows();
    load_decisions(true);
}

session::~session() {
    *alive_ = false;
    free_textures();
}

void session::free_textures() {
    if (image_tex_.id) host_.free_texture(image_tex_.id);
    if (overlay_tex_) host_.free_texture(overlay_tex_);
    if (edit_tex_) host_.free_texture(edit_tex_);
    image_tex_ = {};
    overlay_tex_ = edit_tex_ = 0;
}

// ---- loading ------------------------------------------------------------------------------------

void session::load_info() {
    host_.http_get("/api/info", guard(alive_, [this](http_response r) {
        if (!r.ok()) {
            error_ = response_error(r, "GET /api/info");
            return;
        }
        json j;
        if (!json_parse(r.body, j) || !j.is_object()) {
            error_ = "GET /api/info: the answer is not a JSON object";
            return;
        }
        dataset_ = str_field(j, "dataset");
        const json* sam = field(j, "sam");
        contract_.reset();
        if (sam && sam->is_object()) {
            std::string c = str_field(*sam, "contract");
            if (c == "sam") contract_ = sam_contract::sam1;
            else if (c == "sam2") contract_ = sam_contract::sam2;
            else sam_info_error_ = "GET /api/info: unknown sam.contract '" + c + "' (expected \"sam\" or \"sam2\")";
        }
        info_ok_ = true;
    }));
}

void session::load_rows() {
    host_.http_get("/api/samples", guard(alive_, [this](http_response r) {
        if (!r.ok()) {
            error_ = response_error(r, "GET /api/samples");
            return;
        }
        json j;
        const json* rows = nullptr;
        if (!json_parse(r.body, j) || !(rows = field(j, "rows")) || !rows->is_array()) {
            error_ = "GET /api/samples: the answer has no \"rows\" list";
            return;
        }
        rows_.clear();
        sizes_.clear();
        index_of_.clear();
        rows_.reserve(rows->size());
        for (const json& o : *rows) {
            sample_row s;
            s.id = str_field(o, "id");
            if (const json* id = field(o, "id"); id && id->is_number_integer()) s.id = std::to_string(id->get<int64_t>());
            s.object = str_field(o, "object");
            s.part = str_field(o, "part");
            s.affordance = str_field(o, "affordance");
            s.instruction = str_field(o, "instruction");
            s.judge = str_field(o, "judge");
            s.iou = num_field(o, "iou", -1);
            s.reward = num_field(o, "reward", -1);
            s.items = int(num_field(o, "items", 0));
            index_of_[s.id] = int(rows_.size());
            sizes_.push_back({int(num_field(o, "width", 0)), int(num_field(o, "height", 0))});
            rows_.push_back(std::move(s));
        }
        rows_ok_ = true;
        list_dirty_ = true;
        if (current_ < 0 && !rows_.empty()) open(0);
    }));
}

void session::load_decisions(bool full) {
    poll_in_flight_ = true;
    std::string path = full ? std::string("/api/decisions") : "/api/decisions?since=" + std::to_string(last_seq_);
    host_.http_get(path, guard(alive_, [this, full](http_response r) {
        poll_in_flight_ = false;
        next_poll_ms_ = host_.now_ms() + opt_.poll_interval_ms;
        if (!r.ok()) {
            if (full && !decisions_ok_) error_ = response_error(r, "GET /api/decisions");
            else poll_error_ = response_error(r, "GET /api/decisions");
            return;
        }
        apply_server_lines(r.body, full);
    }));
}

void session::apply_server_lines(const std::string& body, bool full) {
    json j;
    const json* lines = nullptr;
    if (!json_parse(body, j) || !(lines = field(j, "decisions")) || !lines->is_array()) {
        poll_error_ = "GET /api/decisions: the answer has no \"decisions\" list";
        if (full && !decisions_ok_) error_ = poll_error_;
        return;
    }
    const std::string cur_id = current_ >= 0 ? rows_[size_t(current_)].id : std::string();
    const std::string old_note = target(selection_).note;
    if (full) state_ = review_state();
    bool touched_current = full;
    size_t bad = 0;
    for (const json& o : *lines) {
        auto d = decision_parse(o.dump());
        if (!d) {
            ++bad;
            continue;
        }
        touched_current = touched_current || d->id == cur_id;
        state_.apply(d.value());
    }
    last_seq_ = std::max<int64_t>(full ? 0 : last_seq_, int64_t(num_field(j, "last_seq", double(last_seq_))));
    // Our own decisions the journal has acknowledged are now part of what we read: drop them.
    while (!outbox_.empty() && outbox_.front().st == outgoing::state::acked && outbox_.front().seq <= last_seq_)
        outbox_.pop_front();
    reapply_outbox();
    poll_error_ = bad ? "GET /api/decisions: " + std::to_string(bad) + " line(s) could not be read and were skipped"
                      : std::string();
    decisions_ok_ = true;
    if (!lines->empty() || full) list_dirty_ = true;
    if (touched_current || !outbox_.empty()) {
        rebuild_shown_prediction();
        const std::string new_note = target(selection_).note;
        if (note_ == old_note) note_ = new_note;  // the user had not typed: follow the other tab
    }
}

void session::reapply_outbox() {
    for (const outgoing& o : outbox_) {
        if (o.st == outgoing::state::rejected) continue;
        if (o.st == outgoing::state::acked && o.seq <= last_seq_) continue;
        state_.apply(o.d);
    }
}

// ---- posting ------------------------------------------------------------------------------------

void session::enqueue(decision d) {
    d.seq = 0;
    d.user = opt_.user;
    d.client = opt_.client;
    d.time_ms = epoch_ms();
    state_.apply(d);  // shown at once; the journal's answer follows
    outgoing o;
    o.d = std::move(d);
    outbox_.push_back(std::move(o));
    list_dirty_ = true;
    rebuild_shown_prediction();
    pump_posts();
}

void session::pump_posts() {
    if (post_in_flight_) return;
    const double now = host_.now_ms();
    std::vector<size_t> batch;
    for (size_t i = 0; i < outbox_.size(); ++i) {
        outgoing& o = outbox_[i];
        if (o.st == outgoing::state::acked || o.st == outgoing::state::rejected) continue;
        if (o.st == outgoing::state::failed && now < o.retry_at_ms) break;  // keep the journal's order
        batch.push_back(i);
    }
    if (batch.empty()) return;
    json arr = json::array();
    for (size_t i : batch) {
        json line;
        if (!json_parse(decision_to_json(outbox_[i].d), line) || !line.is_object()) continue;
        line.erase("seq");
        arr.push_back(std::move(line));
        outbox_[i].st = outgoing::state::in_flight;
        ++outbox_[i].attempts;
    }
    json body = {{"decisions", std::move(arr)}};
    post_in_flight_ = true;
    // One request at a time, in journal order; its entries are the ones marked in_flight.
    host_.http_post("/api/decisions", body.dump(), guard(alive_, [this](http_response r) {
        post_in_flight_ = false;
        const double now = host_.now_ms();
        std::vector<outgoing*> sent;
        for (outgoing& o : outbox_)
            if (o.st == outgoing::state::in_flight) sent.push_back(&o);
        if (r.ok()) {
            json j;
            const json* seqs = nullptr;
            if (json_parse(r.body, j)) seqs = field(j, "seq");
            for (size_t k = 0; k < sent.size(); ++k) {
                sent[k]->st = outgoing::state::acked;
                sent[k]->seq = seqs && seqs->is_array() && k < seqs->size() && (*seqs)[k].is_number()
                                   ? (*seqs)[k].get<int64_t>()
                                   : 0;
                sent[k]->error.clear();
            }
            journal_error_.clear();
        } else {
            const bool retry = r.status == 0 || r.status >= 500;
            const std::string msg = response_error(r, "POST /api/decisions");
            for (outgoing* o : sent) {
                o->st = retry ? outgoing::state::failed : outgoing::state::rejected;
                o->error = msg;
                o->retry_at_ms = now + opt_.retry_interval_ms;
            }
            journal_error_ = msg + (retry ? " (retrying)" : " (not saved: the server refused it)");
            if (!retry) resync_ = true;  // show the journal's truth again
        }
        pump_posts();
    }));
}

void session::retry_failed() {
    for (outgoing& o : outbox_) {
        if (o.st == outgoing::state::failed || o.st == outgoing::state::rejected) {
            o.st = outgoing::state::failed;
            o.retry_at_ms = 0;
        }
    }
    reapply_outbox();
    list_dirty_ = true;
    rebuild_shown_prediction();
    pump_posts();
}

size_t session::pending() const {
    size_t n = 0;
    for (const outgoing& o : outbox_) n += o.st == outgoing::state::queued || o.st == outgoing::state::in_flight;
    return n;
}
size_t session::failed() const {
    size_t n = 0;
    for (const outgoing& o : outbox_) n += o.st == outgoing::state::failed || o.st == outgoing::state::rejected;
    return n;
}

// ---- update -------------------------------------------------------------------------------------

void session::update() {
    host_.poll();
    const double now = host_.now_ms();
    if (decisions_ok_ && !poll_in_flight_ && (resync_ || now >= next_poll_ms_)) {
        const bool full = resync_;
        resync_ = false;
        load_decisions(full);
    }
    pump_posts();
    sam_pump();
    if (overlay_dirty_) rebuild_overlay();
    // While a stroke paints a large display grid, the edit texture is refreshed at most every 50 ms.
    if (edit_dirty_ && (!stroke_ || grid_.pixels() <= (1u << 20) || now - edit_upload_ms_ >= 50)) {
        rebuild_edit_overlay();
        edit_upload_ms_ = now;
    }
}

// ---- the list -----------------------------------------------------------------------------------

const std::vector<int>& session::filtered() const {
    if (list_dirty_) {
        filtered_ = list_select(rows_, state_, filter_);
        if (extra_.reward_set) {
            std::vector<int> keep;
            keep.reserve(filtered_.size());
            for (int i : filtered_) {
                double r = rows_[size_t(i)].reward;
                if (r >= 0 && r >= extra_.reward_min && r <= extra_.reward_max) keep.push_back(i);
            }
            filtered_.swap(keep);
        }
        list_dirty_ = false;
    }
    return filtered_;
}

review_status session::status_of(int row) const {
    if (row < 0 || size_t(row) >= rows_.size()) return review_status::undecided;
    return state_.status(rows_[size_t(row)].id, rows_[size_t(row)].items);
}

std::vector<std::string> session::distinct(int which) const {
    std::set<std::string> s;
    for (const sample_row& r : rows_) {
        const std::string& v = which == 0 ? r.object : which == 1 ? r.affordance : r.judge;
        if (!v.empty()) s.insert(v);
    }
    return {s.begin(), s.end()};
}

// ---- navigation ---------------------------------------------------------------------------------

void session::open(int row) {
    if (row < 0 || size_t(row) >= rows_.size()) return;
    leave_tool();
    current_ = row;
    ++generation_;
    detail_loaded_ = false;
    detail_error_.clear();
    detail_ = sample_detail();
    selection_ = -1;
    note_ = target(-1).note;
    if (image_tex_.id) host_.free_texture(image_tex_.id);
    image_tex_ = {};
    const extent size = sizes_[size_t(row)];
    grid_ = display_grid_make(size, opt_.max_texture_side);
    shown_pred_ = rle_empty(size.height, size.width);
    overlay_dirty_ = true;
    fit_pending_ = true;
    if (view_.canvas_w > 0) fit();
    const std::string id = url_encode(rows_[size_t(row)].id);
    const int gen = generation_;
    host_.http_get("/api/sample?id=" + id, guard(alive_, [this, gen](http_response r) { on_detail(r, gen); }));
    host_.load_texture("/api/image?id=" + id, opt_.max_texture_side, guard(alive_, [this, gen](texture t) {
        if (gen != generation_) {
            if (t.id) host_.free_texture(t.id);
            return;
        }
        image_tex_ = std::move(t);
    }));
}

int session::position() const {
    const std::vector<int>& f = filtered();
    auto it = std::find(f.begin(), f.end(), current_);
    return it == f.end() ? -1 : int(it - f.begin());
}

void session::next() {
    const std::vector<int>& f = filtered();
    if (f.empty()) return;
    int pos = position();
    if (pos < 0) {
        for (int i : f)
            if (i > current_) return open(i);
        return open(f[0]);
    }
    open(f[size_t(pos + 1) % f.size()]);
}

void session::prev() {
    const std::vector<int>& f = filtered();
    if (f.empty()) return;
    int pos = position();
    if (pos < 0) {
        for (size_t k = f.size(); k-- > 0;)
            if (f[k] < current_) return open(f[k]);
        return open(f.back());
    }
    open(f[(size_t(pos) + f.size() - 1) % f.size()]);
}

bool session::next_undecided() {
    const std::vector<int>& f = filtered();
    if (f.empty()) return false;
    const int pos = position();
    const size_t n = f.size();
    for (size_t k = 1; k <= n; ++k) {
        const int row = f[(size_t(pos < 0 ? -1 : pos) + k + (pos < 0 ? n : 0)) % n];
        if (row == current_) continue;
        if (status_of(row) == review_status::undecided) {
            open(row);
            return true;
        }
    }
    return false;
}

int session::item_count() const {
    if (current_ < 0) return 0;
    if (detail_loaded_) return int(detail_.items.size());
    return rows_[size_t(current_)].items;
}

void session::select(int item) {
    const int n = item_count();
    if (item < -1) item = -1;
    if (item >= n) item = n - 1;
    if (item == selection_) return;
    const tool t = tool_;
    const bool was_editing = editing() || t == tool::sam;
    if (was_editing) leave_tool();
    selection_ = item;
    note_ = target(item).note;
    if (was_editing && t != tool::view) set_tool(t);
}

void session::cycle_selection() {
    const int n = item_count();
    select(selection_ + 1 >= n ? -1 : selection_ + 1);
}

// ---- the detail ---------------------------------------------------------------------------------

void session::on_detail(const http_response& r, int generation) {
    if (generation != generation_) return;
    if (!r.ok()) {
        detail_error_ = response_error(r, "GET /api/sample?id=" + rows_[size_t(current_)].id);
        return;
    }
    json j;
    if (!json_parse(r.body, j) || !j.is_object()) {
        detail_error_ = "GET /api/sample: the answer is not a JSON object";
        return;
    }
    sample_detail d;
    const sample_row& row = rows_[size_t(current_)];
    d.index = current_;
    d.id = row.id;
    const json* s = field(j, "sample");
    if (s && s->is_object()) {
        d.width = int(num_field(*s, "width", 0));
        d.height = int(num_field(*s, "height", 0));
        d.instruction = str_field(*s, "instruction");
        d.object = str_field(*s, "object");
        d.part = str_field(*s, "part");
        d.affordance = str_field(*s, "affordance");
        if (const json* gt = field(*s, "gt"); gt && gt->is_object()) {
            if (const json* bs = field(*gt, "boxes"); bs && bs->is_array())
                for (const json& b : *bs) {
                    double v[4];
                    if (numbers(&b, 4, v)) d.gt_boxes.push_back({v[0], v[1], v[2], v[3]});
                }
            if (const json* ps = field(*gt, "points"); ps && ps->is_array())
                for (const json& p : *ps) {
                    double v[2];
                    if (numbers(&p, 2, v)) d.gt_points.push_back({v[0], v[1]});
                }
        }
    }
    if (d.width <= 0 || d.height <= 0) {
        d.width = sizes_[size_t(current_)].width;
        d.height = sizes_[size_t(current_)].height;
    }
    const extent size{d.width, d.height};
    std::vector<std::string> problems;
    d.gt = rle_field(field(j, "gt"));
    if (d.gt && d.gt->size() != size) {
        problems.push_back("the GT mask is " + std::to_string(d.gt->width) + "x" + std::to_string(d.gt->height) +
                           ", not the sample's size: not shown");
        d.gt.reset();
    }
    const json* p = field(j, "prediction");
    if (p && p->is_object()) {
        d.has_prediction = true;
        if (const json* resp = field(*p, "response"); resp && resp->is_string()) {
            d.has_response = true;
            d.response_text = resp->get<std::string>();
            d.parsed = response_parse(d.response_text);
        }
        const std::string coords = str_field(*p, "coords");
        auto map_item = [&](item_view& it, const std::string& space) {
            if (space != "model840") return;
            if (it.has_box) it.box = box_model_to_original(it.box, size);
            if (it.has_point) it.pt = point_model_to_original(it.pt, size);
        };
        if (const json* items = field(*p, "items"); items && items->is_array()) {
            // ref: docs/formats.md: `items` are in `items_coords`, else `coords`, else original pixels.
            d.items_source = "items";
            d.coords = str_field(*p, "items_coords", coords.empty() ? "original" : coords);
            for (const json& o : *items) {
                item_view it;
                double v[4];
                if ((it.has_box = numbers(field(o, "bbox_2d"), 4, v))) it.box = {v[0], v[1], v[2], v[3]};
                if ((it.has_point = numbers(field(o, "point_2d"), 2, v))) it.pt = {v[0], v[1]};
                it.affordance = str_field(o, "affordance");
                map_item(it, d.coords);
                d.items.push_back(std::move(it));
            }
        } else if (d.has_response && d.parsed.answer.state != block_state::none) {
            // ref: docs/formats.md "Segmented predictions": a line without `coords` is the reasoner's space.
            d.items_source = "answer";
            d.coords = coords.empty() ? "model840" : coords;
            for (const answer_item& a : d.parsed.parsed.items) {
                item_view it;
                it.has_box = a.bbox_ok;
                it.box = a.bbox;
                it.has_point = a.point_ok;
                it.pt = a.point;
                it.affordance = a.affordance;
                map_item(it, d.coords);
                d.items.push_back(std::move(it));
            }
        }
        if (const json* ims = field(*p, "item_masks"); ims && ims->is_array()) {
            for (size_t k = 0; k < ims->size(); ++k) {
                auto m = rle_field(&(*ims)[k]);
                if (m && m->size() != size) {
                    problems.push_back("item_masks[" + std::to_string(k) + "] has another size: not shown");
                    m.reset();
                }
                if (k >= d.items.size()) d.items.emplace_back();
                d.items[k].mask = std::move(m);
            }
        }
        if (const json* ms = field(*p, "masks"); ms && ms->is_array()) {
            for (size_t k = 0; k < ms->size(); ++k) {
                auto m = rle_field(&(*ms)[k]);
                if (m && m->size() == size) d.pred_masks.push_back(std::move(*m));
                else problems.push_back("masks[" + std::to_string(k) + "] is not a COCO RLE of the sample's size: not shown");
            }
        }
        if (const json* jd = field(*p, "judge")) {
            if (jd->is_string()) {
                d.judge = jd->get<std::string>();
            } else if (jd->is_object()) {  // affordance judge: {verdict, score, reason, judge, decision, ...}
                auto text = [&](const char* k) {
                    const json* v = field(*jd, k);
                    return v && v->is_string() ? v->get<std::string>() : std::string();
                };
                d.judge = text("verdict");
                if (const json* sc = field(*jd, "score"); sc && sc->is_number()) {
                    char b[32];
                    std::snprintf(b, sizeof b, " (score %g/10)", sc->get<double>());
                    d.judge += b;
                }
                if (!text("decision").empty()) d.judge += " -> " + text("decision");
                if (!text("judge").empty()) d.judge += " [" + text("judge") + "]";
                if (!text("reason").empty()) d.judge += ": " + text("reason");
                if (d.judge.empty()) d.judge = jd->dump();
            } else {
                d.judge = jd->dump();
            }
        }
    }
    if (d.judge.empty()) d.judge = row.judge;
    if (const json* e = field(j, "eval"); e && e->is_object()) {
        d.has_eval = field(*e, "iou") && field(*e, "iou")->is_number();
        d.iou = num_field(*e, "iou", 0);
        d.intersection = uint64_t(num_field(*e, "intersection", 0));
        d.union_ = uint64_t(num_field(*e, "union", 0));
        d.gt_area = uint64_t(num_field(*e, "gt_area", 0));
        d.pred_area = uint64_t(num_field(*e, "pred_area", 0));
    }
    if (const json* rw = field(j, "reward"); rw && rw->is_object()) {
        d.has_reward = true;
        d.reward_total = num_field(*rw, "total", 0);
        if (const json* t = field(*rw, "terms"); t && t->is_object())
            for (auto it = t->begin(); it != t->end(); ++it)
                d.reward_terms.emplace_back(it.key(), it.value().is_number() ? format_number(it.value().get<double>(), 4)
                                                                           : it.value().dump());
    }
    detail_ = std::move(d);
    detail_loaded_ = true;
    detail_error_.clear();
    for (const std::string& s2 : problems) detail_error_ += (detail_error_.empty() ? "" : "; ") + s2;
    if (size != sizes_[size_t(current_)]) {
        sizes_[size_t(current_)] = size;
        grid_ = display_grid_make(size, opt_.max_texture_side);
        fit_pending_ = true;
        if (view_.canvas_w > 0) fit();
    }
    rebuild_shown_prediction();
}

void session::rebuild_shown_prediction() {
    if (current_ < 0) return;
    const extent size = sizes_[size_t(current_)];
    shown_pred_ = rle_empty(size.height, size.width);
    overlay_dirty_ = true;
    if (!detail_loaded_) return;
    const sample_review* r = state_.find(detail_.id);
    if (r && r->sample.mask && r->sample.mask->size() == size) {
        shown_pred_ = *r->sample.mask;
        return;
    }
    std::vector<rle> parts;
    bool any_item_mask = false;
    for (const item_view& it : detail_.items) any_item_mask = any_item_mask || it.mask.has_value();
    if (any_item_mask) {
        for (size_t k = 0; k < detail_.items.size(); ++k) {
            const target_state* t = nullptr;
            if (r) {
                auto f = r->items.find(int(k));
                if (f != r->items.end() && f->second.mask && f->second.mask->size() == size) t = &f->second;
            }
            if (t) parts.push_back(*t->mask);
            else if (detail_.items[k].mask) parts.push_back(*detail_.items[k].mask);
        }
    } else {
        parts = detail_.pred_masks;
        if (r)
            for (const auto& [k, t] : r->items)
                if (t.mask && t.mask->size() == size) parts.push_back(*t.mask);
    }
    if (parts.empty()) return;
    if (parts.size() == 1) {
        shown_pred_ = std::move(parts[0]);
        return;
    }
    auto m = rle_merge(parts);
    if (m) shown_pred_ = std::move(m.value());
}

// ---- decisions ----------------------------------------------------------------------------------

target_state session::target(int item) const {
    if (current_ < 0) return {};
    const sample_review* r = state_.find(rows_[size_t(current_)].id);
    if (!r) return {};
    if (item < 0) return r->sample;
    auto it = r->items.find(item);
    return it == r->items.end() ? target_state() : it->second;
}

decision session::make_decision(int item, const target_state& t) const {
    decision d;
    d.id = rows_[size_t(current_)].id;
    d.item = item;
    d.v = t.v;
    d.note = t.note;
    d.mask = t.mask;
    d.mask_source = t.mask ? t.mask_source : std::string();
    return d;
}

bool session::post_target(int item, target_state t) {
    if (current_ < 0) return false;
    const target_state before = target(item);
    if (!t.mask) t.mask_source.clear();
    if (same_target(before, t)) return false;
    undo_.push_back({rows_[size_t(current_)].id, item, before, t});
    redo_.clear();
    enqueue(make_decision(item, t));
    return true;
}

bool session::decide(verdict v) {
    target_state t = target(selection_);
    t.v = v;
    t.note = note_;
    return post_target(selection_, std::move(t));
}

bool session::set_note(const std::string& note) {
    note_ = note;
    target_state t = target(selection_);
    t.note = note;
    return post_target(selection_, std::move(t));
}

bool session::discard_fix() {
    target_state t = target(selection_);
    if (!t.mask) return false;
    t.mask.reset();
    return post_target(selection_, std::move(t));
}

bool session::undo() {
    if (undo_.empty()) return false;
    undo_entry e = std::move(undo_.back());
    undo_.pop_back();
    auto it = index_of_.find(e.id);
    if (it == index_of_.end()) return false;
    if (it->second != current_) open(it->second);
    selection_ = e.item;
    enqueue(decision_restoring(e.id, e.item, e.before));
    note_ = e.before.note;
    redo_.push_back(std::move(e));
    return true;
}

bool session::redo() {
    if (redo_.empty()) return false;
    undo_entry e = std::move(redo_.back());
    redo_.pop_back();
    auto it = index_of_.find(e.id);
    if (it == index_of_.end()) return false;
    if (it->second != current_) open(it->second);
    selection_ = e.item;
    enqueue(decision_restoring(e.id, e.item, e.after));
    note_ = e.after.note;
    undo_.push_back(std::move(e));
    return true;
}

// ---- tools --------------------------------------------------------------------------------------

std::string session::sam_unavailable() const {
    std::string why = sam_model_unavailable();
    if (why.empty() || sam_uses_grabcut()) return {};
    if (info_ok_ && !contract_ && sam_info_error_.empty()) {
        const std::string g = host_.grabcut_unavailable_reason();
        if (!g.empty()) why += " (GrabCut is not available either: " + g + ")";
    }
    return why;
}

bool session::sam_uses_grabcut() const {
    // Only when the server says it has no SAM model: while GET /api/info is pending, or when the server
    // has one that the host cannot run, the SAM tool says why instead of switching methods.
    return info_ok_ && !contract_ && sam_info_error_.empty() && host_.grabcut_unavailable_reason().empty();
}

std::string session::sam_backend() const {
    if (sam_uses_grabcut()) return "grabcut";
    if (contract_ && sam_model_unavailable().empty()) return sam_contract_name(*contract_);
    return {};
}

std::string session::sam_model_unavailable() const {
    std::string h = host_.sam_unavailable_reason();
    if (!h.empty()) return h;
    if (!sam_info_error_.empty()) return sam_info_error_;
    if (info_ok_ && !contract_)
        return "the review server has no SAM model (GET /api/info: sam is null): start it with "
               "--sam sam2:ENCODER.onnx,DECODER.onnx to fix masks with clicks; the brush works without it";
    if (!info_ok_) return "waiting for GET /api/info";
    return {};
}

sam_frame session::frame() const {
    extent size = current_ >= 0 ? sizes_[size_t(current_)] : extent{};
    return sam_frame_make(contract_.value_or(sam_contract::sam2), size);
}

void session::set_tool(tool t) {
    if (current_ < 0) return;
    if (t == tool::view) {
        tool_ = tool::view;
        return;
    }
    if (t == tool::sam) {
        if (tool_ == tool::sam) return;
        tool_ = tool::sam;
        sam_.clear();
        sam_seed_item_ = -1;
        sam_error_ = sam_unavailable();
        if (!sam_error_.empty()) return;
        if (detail_loaded_ && selection_ >= 0 && size_t(selection_) < detail_.items.size()) {
            const item_view& it = detail_.items[size_t(selection_)];
            if (it.has_box || it.has_point) {
                const extent size{detail_.width, detail_.height};
                sam_prompt_input in;
                if (it.has_point) {
                    point p = it.pt;
                    point_clip(p, size);
                    in.points.push_back(p);
                    in.labels.push_back(1);
                }
                if (it.has_box) {
                    aff::box b = it.box;
                    box_clip(b, size);
                    in.box = b;
                }
                sam_seed_item_ = selection_;
                sam_push(std::move(in), 0);
            }
        }
        return;
    }
    tool_ = t;
    ensure_edit_from_selection();
}

void session::ensure_edit_from_selection() {
    if (editing() || current_ < 0) return;
    const extent size = sizes_[size_t(current_)];
    if (size.width <= 0 || size.height <= 0) return;
    const target_state t = target(selection_);
    rle src = rle_empty(size.height, size.width);
    if (t.mask && t.mask->size() == size) src = *t.mask;
    else if (selection_ >= 0 && detail_loaded_ && size_t(selection_) < detail_.items.size() &&
             detail_.items[size_t(selection_)].mask)
        src = *detail_.items[size_t(selection_)].mask;
    else if (selection_ < 0) src = shown_pred_;
    edit_ = mask(size.width, size.height);
    if (src.size() == size) (void)rle_decode(src, edit_.span());
    edit_area_ = int64_t(rle_area(src));
    edit_dirty_ = true;
}

void session::sam_push(sam_prompt_input in, int user_clicks) {
    if (sam_.size() >= std::max<size_t>(2, opt_.sam_history)) sam_.erase(sam_.begin());
    sam_step s;
    s.uid = ++sam_uid_;
    s.input = std::move(in);
    s.user_clicks = user_clicks;
    sam_.push_back(std::move(s));
    sam_pump();
}

void session::sam_pump() {
    if (sam_in_flight_ || tool_ != tool::sam || sam_.empty()) return;
    sam_step& top = sam_.back();
    if (top.has_result || top.requested) return;
    top.requested = true;
    if (!sam_unavailable().empty()) {
        top.error = sam_error_ = sam_unavailable();
        return;
    }
    if (sam_uses_grabcut()) {
        grabcut_start(top);
        return;
    }
    const sam_frame f = frame();
    auto enc = sam_prompt_encode(f, top.input, sam_prompt_defaults(f.contract));
    if (!enc) {
        top.error = sam_error_ = "SAM prompt: " + enc.error().message;
        return;
    }
    top.sent = enc.value();
    sam_decode_request req;
    req.embedding_path = "/api/embedding?id=" + url_encode(rows_[size_t(current_)].id);
    req.point_coords = top.sent.coords;
    req.point_labels = top.sent.labels;
    req.width = f.original.width;
    req.height = f.original.height;
    // ref: sam-onnx.md "Refine": the kept candidate's low-res logits of the previous step.
    for (size_t k = sam_.size() - 1; k-- > 0;) {
        const sam_step& prev = sam_[k];
        if (prev.has_result && prev.chosen >= 0) {
            const size_t plane = size_t(sam_low_res) * sam_low_res;
            req.mask_input.assign(prev.low_res.begin() + ptrdiff_t(plane * size_t(prev.chosen)),
                                  prev.low_res.begin() + ptrdiff_t(plane * size_t(prev.chosen + 1)));
            break;
        }
    }
    sam_in_flight_ = true;
    const uint64_t uid = top.uid;
    host_.sam_decode(req, guard(alive_, [this, uid](sam_decode_result r) {
        sam_in_flight_ = false;
        sam_ms_ = r.millis;
        auto it = std::find_if(sam_.begin(), sam_.end(), [uid](const sam_step& s) { return s.uid == uid; });
        if (it == sam_.end()) {
            sam_pump();
            return;
        }
        const size_t plane = size_t(sam_low_res) * sam_low_res;
        if (!r.error.empty()) {
            it->error = sam_error_ = "SAM decoder: " + r.error;
        } else if (r.candidates <= 0 || r.low_res.size() != plane * size_t(r.candidates) ||
                   r.scores.size() != size_t(r.candidates)) {
            it->error = sam_error_ = "SAM decoder: " + std::to_string(r.candidates) + " candidates with " +
                                     std::to_string(r.low_res.size()) + " logits and " +
                                     std::to_string(r.scores.size()) + " scores (expected C x 256 x 256 and C)";
        } else {
            it->has_result = true;
            it->low_res = std::move(r.low_res);
            it->scores = std::move(r.scores);
            it->candidates = r.candidates;
            it->chosen = sam_select(it->scores.data(), it->candidates);
            it->error.clear();
            sam_error_.clear();
        }
        if (&*it == &sam_.back()) sam_apply_top();
        sam_pump();
    }));
}

void session::grabcut_start(sam_step& top) {
    const extent size = sizes_[size_t(current_)];
    grabcut_request req;
    req.image_path = "/api/image?id=" + rows_[size_t(current_)].id;
    req.width = size.width;
    req.height = size.height;
    if (top.input.box) {
        req.has_box = true;
        req.box[0] = top.input.box->x1;
        req.box[1] = top.input.box->y1;
        req.box[2] = top.input.box->x2;
        req.box[3] = top.input.box->y2;
    }
    for (size_t k = 0; k < top.input.points.size(); ++k) {
        req.points.push_back(top.input.points[k].x);
        req.points.push_back(top.input.points[k].y);
        req.labels.push_back(top.input.labels[k]);
    }
    if (!req.has_box && std::find(req.labels.begin(), req.labels.end(), 1) == req.labels.end()) {
        top.error = sam_error_ = "GrabCut needs a box (drag one) or a positive click";
        return;
    }
    sam_in_flight_ = true;
    const uint64_t uid = top.uid;
    host_.grabcut(req, guard(alive_, [this, uid, size](grabcut_result r) {
        sam_in_flight_ = false;
        sam_ms_ = r.millis;
        auto it = std::find_if(sam_.begin(), sam_.end(), [uid](const sam_step& s) { return s.uid == uid; });
        if (it == sam_.end() || size != sizes_[size_t(current_)]) {
            sam_pump();
            return;
        }
        if (!r.error.empty()) {
            it->error = sam_error_ = "GrabCut: " + r.error;
        } else if (r.w < 0 || r.h < 0 || r.mask.size() != size_t(r.w) * size_t(r.h) || r.x0 < 0 || r.y0 < 0 ||
                   int64_t(r.x0) + r.w > size.width || int64_t(r.y0) + r.h > size.height) {
            it->error = sam_error_ = "GrabCut: a " + std::to_string(r.w) + "x" + std::to_string(r.h) + " region at (" +
                                     std::to_string(r.x0) + ", " + std::to_string(r.y0) + ") with " +
                                     std::to_string(r.mask.size()) + " mask bytes does not fit the " +
                                     std::to_string(size.width) + "x" + std::to_string(size.height) + " image";
        } else {
            // Pasted into a full-size mask only long enough to encode it: steps keep RLE.
            mask m(size.width, size.height);
            for (int y = 0; y < r.h; ++y) {
                uint8_t* row = m.data() + size_t(r.y0 + y) * size_t(size.width) + size_t(r.x0);
                const uint8_t* src = r.mask.data() + size_t(y) * size_t(r.w);
                for (int x = 0; x < r.w; ++x) row[x] = src[x] ? 1 : 0;
            }
            it->grabcut = rle_encode(m.view());
            it->has_result = true;
            it->candidates = 1;
            it->chosen = 0;
            it->scores.clear();
            it->note = r.note;
            it->error.clear();
            sam_error_.clear();
        }
        if (&*it == &sam_.back()) sam_apply_top();
        sam_pump();
    }));
}

void session::sam_apply_top() {
    if (sam_.empty()) {
        edit_ = mask();
        edit_area_ = 0;
        sam_made_ = false;
        edit_dirty_ = true;
        return;
    }
    const sam_step& top = sam_.back();
    if (!top.has_result) {
        sam_pump();
        return;
    }
    const size_t plane = size_t(sam_low_res) * sam_low_res;
    edit_ = mask();  // free the old buffer first: never two full-size masks
    sam_made_grabcut_ = top.grabcut.has_value();
    if (top.grabcut) {
        edit_ = mask(top.grabcut->width, top.grabcut->height);
        (void)rle_decode(*top.grabcut, edit_.span());
    } else {
        edit_ = sam_low_res_to_mask(frame(), top.low_res.data() + plane * size_t(top.chosen));
    }
    edit_area_ = mask_area(edit_.view());
    sam_made_ = true;
    brush_made_ = false;
    brush_undo_.clear();
    edit_dirty_ = true;
}

void session::sam_click(point image_px, bool positive) {
    if (tool_ != tool::sam || current_ < 0) return;
    if (std::string why = sam_unavailable(); !why.empty()) {
        sam_error_ = why;
        return;
    }
    const extent size = sizes_[size_t(current_)];
    point p{std::floor(image_px.x), std::floor(image_px.y)};
    point_clip(p, size);
    sam_prompt_input in = sam_.empty() ? sam_prompt_input() : sam_.back().input;
    in.points.push_back(p);
    in.labels.push_back(positive ? 1 : 0);
    sam_push(std::move(in), sam_clicks() + 1);
}

void session::sam_box(aff::box b) {
    if (tool_ != tool::sam || current_ < 0) return;
    if (std::string why = sam_unavailable(); !why.empty()) {
        sam_error_ = why;
        return;
    }
    const extent size = sizes_[size_t(current_)];
    aff::box n{std::floor(std::min(b.x1, b.x2)), std::floor(std::min(b.y1, b.y2)), std::floor(std::max(b.x1, b.x2)),
               std::floor(std::max(b.y1, b.y2))};
    box_clip(n, size);
    sam_prompt_input in = sam_.empty() ? sam_prompt_input() : sam_.back().input;
    in.box = n;
    sam_push(std::move(in), sam_clicks());
}

bool session::sam_undo() {
    if (sam_.empty()) return false;
    if (sam_.size() == 1 && sam_seed_item_ >= 0) return false;  // the seed stays
    sam_.pop_back();
    sam_apply_top();
    return true;
}

void session::sam_clear() {
    if (sam_seed_item_ >= 0 && !sam_.empty()) sam_.resize(1);
    else sam_.clear();
    sam_error_.clear();
    sam_apply_top();
}

bool session::sam_pick(int candidate) {
    if (sam_.empty() || !sam_.back().has_result) return false;
    sam_step& top = sam_.back();
    if (candidate < 0 || candidate >= top.candidates) return false;
    top.chosen = candidate;
    sam_apply_top();
    return true;
}

void session::brush_begin(point image_px) {
    if (tool_ != tool::brush && tool_ != tool::eraser) return;
    ensure_edit_from_selection();
    if (!editing()) return;
    if (brush_undo_.size() >= std::max<size_t>(1, opt_.brush_history)) brush_undo_.erase(brush_undo_.begin());
    brush_undo_.push_back(rle_encode(edit_.view()));
    stroke_ = true;
    const uint8_t value = tool_ == tool::brush ? 1 : 0;
    const int64_t changed = mask_paint_disc(edit_.span(), image_px, brush_radius_, value).changed;
    edit_area_ += value ? changed : -changed;
    stroke_last_ = image_px;
    brush_made_ = true;
    edit_dirty_ = true;
}

void session::brush_move(point image_px) {
    if (!stroke_ || !editing()) return;
    const uint8_t value = tool_ == tool::brush ? 1 : 0;
    const int64_t changed = mask_paint_stroke(edit_.span(), stroke_last_, image_px, brush_radius_, value).changed;
    edit_area_ += value ? changed : -changed;
    stroke_last_ = image_px;
    if (changed) edit_dirty_ = true;
}

void session::brush_end() {
    stroke_ = false;
    edit_dirty_ = true;
}

bool session::brush_undo() {
    if (brush_undo_.empty() || !editing()) return false;
    const rle r = std::move(brush_undo_.back());
    brush_undo_.pop_back();
    if (r.size() != edit_.size()) return false;
    (void)rle_decode(r, edit_.span());
    edit_area_ = int64_t(rle_area(r));
    edit_dirty_ = true;
    return true;
}

std::string session::edit_source() const {
    std::string s = sam_made_ && sam_made_grabcut_ ? "grabcut"
                    : sam_made_ && contract_       ? sam_contract_name(*contract_)
                                                   : "";
    if (brush_made_) s += s.empty() ? "brush" : "+brush";
    return s;
}

bool session::save_fix() {
    if (!editing() || current_ < 0) return false;
    target_state t = target(selection_);
    t.v = verdict::accept;
    t.note = note_;
    t.mask = rle_encode(edit_.view());
    t.mask_source = edit_source().empty() ? "brush" : edit_source();
    const bool posted = post_target(selection_, std::move(t));
    leave_tool();
    return posted;
}

void session::leave_tool() {
    tool_ = tool::view;
    sam_.clear();
    sam_seed_item_ = -1;
    sam_error_.clear();
    edit_ = mask();
    edit_area_ = 0;
    brush_undo_.clear();
    sam_made_ = brush_made_ = false;
    stroke_ = false;
    edit_dirty_ = true;
}

// ---- view and overlays --------------------------------------------------------------------------

void session::set_canvas(float x, float y, float w, float h) {
    view_.canvas_x = x;
    view_.canvas_y = y;
    view_.canvas_w = w;
    view_.canvas_h = h;
    if (fit_pending_ && w > 0 && h > 0) fit();
}

void session::fit() {
    if (current_ < 0) return;
    const extent size = sizes_[size_t(current_)];
    if (size.width <= 0 || size.height <= 0 || view_.canvas_w <= 0 || view_.canvas_h <= 0) return;
    view_.zoom = std::min(double(view_.canvas_w) / size.width, double(view_.canvas_h) / size.height);
    view_.pan_x = (view_.canvas_w - size.width * view_.zoom) / 2;
    view_.pan_y = (view_.canvas_h - size.height * view_.zoom) / 2;
    fit_pending_ = false;
}

void session::zoom_at(double factor, point screen) {
    const point c = view_.to_image(screen);
    view_.zoom = std::clamp(view_.zoom * factor, 1e-3, 64.0);
    view_.pan_x = screen.x - view_.canvas_x - c.x * view_.zoom;
    view_.pan_y = screen.y - view_.canvas_y - c.y * view_.zoom;
}

void session::pan(double dx, double dy) {
    view_.pan_x += dx;
    view_.pan_y += dy;
}

void session::rebuild_overlay() {
    overlay_dirty_ = false;
    if (current_ < 0 || grid_.pixels() == 0) return;
    const size_t n = grid_.pixels();
    std::vector<uint8_t> rgba(4 * n, 0);
    uint8_t* labels = rgba.data() + 3 * n;
    const bool need_pred = overlay_.pred || overlay_.diff, need_gt = overlay_.gt || overlay_.diff;
    if (need_pred) raster_rle(grid_, shown_pred_, label_pred, labels);
    if (need_gt && detail_loaded_ && detail_.gt) raster_rle(grid_, *detail_.gt, label_gt, labels);
    overlay_colorize(labels, n, overlay_, rgba.data());
    overlay_tex_ = host_.upload_rgba(overlay_tex_, rgba.data(), grid_.tw, grid_.th);
}

void session::rebuild_edit_overlay() {
    edit_dirty_ = false;
    if (!editing() || grid_.pixels() == 0) return;
    const size_t n = grid_.pixels();
    std::vector<uint8_t> rgba(4 * n, 0);
    uint8_t* labels = rgba.data() + 3 * n;
    raster_mask(grid_, edit_.view(), label_edit, labels);
    overlay_colorize(labels, n, overlay_, rgba.data());
    edit_tex_ = host_.upload_rgba(edit_tex_, rgba.data(), grid_.tw, grid_.th);
}

// ---- export -------------------------------------------------------------------------------------

void session::export_start(const std::string& format) {
    if (export_busy_) return;
    export_busy_ = true;
    export_error_.clear();
    export_report_.clear();
    json body = {{"format", format}};
    host_.http_post("/api/export", body.dump(), guard(alive_, [this](http_response r) {
        export_busy_ = false;
        if (!r.ok()) {
            export_error_ = response_error(r, "POST /api/export");
            return;
        }
        json j;
        export_report_ = json_parse(r.body, j) ? j.dump(2) : r.body;
    }));
}

// ---- frame statistics and state -----------------------------------------------------------------

void session::frame_tick() {
    const double now = host_.now_ms();
    if (last_tick_ >= 0) {
        last_frame_ = now - last_tick_;
        if (frame_ms_.size() < 120) frame_ms_.push_back(last_frame_);
        else frame_ms_[frame_next_] = last_frame_;
        frame_next_ = (frame_next_ + 1) % 120;
    }
    last_tick_ = now;
}

frame_stats session::frame_times() const {
    frame_stats s;
    s.count = frame_ms_.size();
    s.last = last_frame_;
    if (frame_ms_.empty()) return s;
    std::vector<double> v = frame_ms_;
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (double x : v) sum += x;
    s.mean = sum / double(v.size());
    s.max = v.back();
    s.p95 = v[std::min(v.size() - 1, size_t(std::ceil(0.95 * double(v.size()))) - 1)];
    return s;
}

std::string session::state_json() const {
    json j;
    j["ready"] = ready();
    j["samples"] = rows_.size();
    j["filtered"] = filtered().size();
    j["decided"] = decided();
    j["error"] = error_;
    if (current_ >= 0) {
        const sample_row& row = rows_[size_t(current_)];
        json c;
        c["index"] = current_;
        c["id"] = row.id;
        c["position"] = position();
        c["status"] = review_status_name(status_of(current_));
        c["sample_verdict"] = verdict_name(target(-1).v);
        c["sample_note"] = target(-1).note;
        c["sample_fixed"] = target(-1).mask.has_value();
        c["selection"] = selection_;
        json items = json::array();
        for (int k = 0; k < item_count(); ++k) {
            const target_state t = target(k);
            json it = {{"verdict", verdict_name(t.v)}, {"note", t.note}, {"fixed", t.mask.has_value()}};
            if (detail_loaded_) {
                const item_view& v = detail_.items[size_t(k)];
                it["box"] = v.has_box ? json::array({v.box.x1, v.box.y1, v.box.x2, v.box.y2}) : json();
                it["point"] = v.has_point ? json::array({v.pt.x, v.pt.y}) : json();
                it["affordance"] = v.affordance;
            }
            items.push_back(std::move(it));
        }
        c["items"] = std::move(items);
        c["mask_area"] = rle_area(shown_pred_);
        c["loading"] = !detail_loaded_;
        c["detail_error"] = detail_error_;
        c["has_gt"] = detail_loaded_ && detail_.gt.has_value();
        c["iou"] = detail_loaded_ && detail_.has_eval ? json(detail_.iou) : json();
        c["note"] = note_;
        j["current"] = std::move(c);
    } else {
        j["current"] = nullptr;
    }
    const extent size = current_ >= 0 ? sizes_[size_t(current_)] : extent{};
    const point a = view_.to_screen({0, 0}), b = view_.to_screen({double(size.width), double(size.height)});
    j["view"] = {{"image_screen", {a.x, a.y, b.x, b.y}},
                 {"image_size", {size.width, size.height}},
                 {"zoom", view_.zoom},
                 {"canvas", {view_.canvas_x, view_.canvas_y, view_.canvas_w, view_.canvas_h}},
                 {"texture_size", {image_tex_.width, image_tex_.height}},
                 {"texture_error", image_tex_.error},
                 {"overlay_size", {grid_.tw, grid_.th}}};
    j["tool"] = tool_name(tool_);
    {
        json s;
        const std::string why = sam_unavailable();
        s["available"] = why.empty();
        s["reason"] = why;
        s["contract"] = contract_ ? json(sam_contract_name(*contract_)) : json();
        const std::string backend = sam_backend();
        s["backend"] = backend.empty() ? json() : json(backend);
        s["note"] = sam_top() ? sam_top()->note : std::string();
        s["clicks"] = sam_clicks();
        s["steps"] = sam_.size();
        s["seeded"] = sam_seeded();
        s["seed_item"] = sam_seed_item_;
        s["busy"] = sam_in_flight_;
        json cands = json::array();
        int chosen = -1;
        json box = nullptr, pts = json::array();
        if (const sam_step* t = sam_top()) {
            for (float f : t->scores) cands.push_back(f);
            chosen = t->has_result ? t->chosen : -1;
            if (t->input.box) box = {t->input.box->x1, t->input.box->y1, t->input.box->x2, t->input.box->y2};
            for (size_t k = 0; k < t->input.points.size(); ++k)
                pts.push_back({t->input.points[k].x, t->input.points[k].y, t->input.labels[k]});
        }
        s["candidates"] = std::move(cands);
        s["chosen"] = chosen;
        s["box"] = std::move(box);
        s["points"] = std::move(pts);
        s["edit_area"] = edit_area_;
        s["editing"] = editing();
        s["edit_source"] = edit_source();
        s["last_error"] = sam_error_;
        s["decode_ms"] = sam_ms_;
        s["brush_radius"] = brush_radius_;
        j["sam"] = std::move(s);
    }
    j["journal"] = {{"last_seq", last_seq_}, {"pending", pending()}, {"failed", failed()},
                    {"error", journal_error()}, {"undo", undo_.size()}, {"redo", redo_.size()}};
    j["overlay"] = {{"pred", overlay_.pred}, {"gt", overlay_.gt}, {"diff", overlay_.diff}, {"opacity", opacity_}};
    const frame_stats f = frame_times();
    j["frame_ms"] = {{"last", f.last}, {"mean", f.mean}, {"p95", f.p95}, {"max", f.max}, {"count", f.count}};
    j["help"] = help_;
    j["export"] = {{"busy", export_busy_}, {"report", export_report_}, {"error", export_error_}};
    return j.dump();
}

}  // namespace aff::studio
