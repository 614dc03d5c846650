// session.h - the review studio's logic without any drawing: the sample list and its filters, the
// current sample and its selection, decisions (posted at once, replayed, polled, undo/redo), the SAM
// click tool, the brush and the edit mask, the view transform and the overlay textures. app.cpp draws
// it with Dear ImGui; tests drive it directly with a host (host.h) of their own.
//
//   aff::studio::session s(host, options);
//   each frame: s.update();   // delivers host callbacks, polls decisions, (re)builds overlay textures
//   s.next(); s.decide(aff::verdict::accept); s.undo();
//   s.set_tool(tool::sam); s.sam_click({120, 80}, true); s.sam_pick(1); s.save_fix();
//
// Coordinate frames (stated once for the whole studio):
//  - IMAGE coordinates are ORIGINAL pixels (W x H of the sample; top-left origin). Pixel (x, y) covers
//    the continuous square [x, x+1) x [y, y+1); clicks are the integer address floor(continuous).
//    Boxes are inclusive (geometry.h). Answer items are mapped into original pixels on load.
//  - SCREEN coordinates are ImGui display coordinates (CSS pixels in the browser). The view maps
//    continuous image coordinates c to screen: s = canvas_origin + pan + c * zoom (zoom = screen pixels
//    per original pixel). The whole image is drawn at [to_screen(0, 0), to_screen(W, H)].
//  - SAM prompts go through aff::sam_prompt_encode in the contract's 1024 frame (aff/sam.h).
//  - Overlay textures are at the DISPLAY size (overlay_raster.h), at most max_texture_side.
//
// Memory: the image is a texture; masks are kept as RLE. The only full-size buffer is the edit mask,
// which exists only while a fix is being made (SAM tool, brush, eraser) and is freed on save / Esc.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "aff/geometry.h"
#include "aff/mask.h"
#include "aff/response.h"
#include "aff/review.h"
#include "aff/rle.h"
#include "aff/sam.h"
#include "studio/host.h"
#include "studio/overlay_raster.h"

namespace aff::studio {

enum class tool { view, sam, brush, eraser };
const char* tool_name(tool t);  // "view" | "sam" | "brush" | "eraser"

struct session_options {
    std::string user;             // written into decisions ("" = the server's --user)
    std::string client;           // this tab / window's id
    int max_texture_side = 4096;  // image and overlay textures are at most this on their long side
    double poll_interval_ms = 2000;   // GET /api/decisions?since= period
    double retry_interval_ms = 2000;  // a failed POST (transport error or 5xx) is retried after this
    size_t sam_history = 12;          // SAM steps kept for undo (each holds C x 256 x 256 floats: 0.75 MB for C = 3)
    size_t brush_history = 24;        // brush strokes kept for undo (as RLE)
};

// The view: where the image lies on the screen.
struct view_transform {
    float canvas_x = 0, canvas_y = 0, canvas_w = 0, canvas_h = 0;  // the canvas rectangle (screen)
    double zoom = 1;                // screen pixels per original pixel
    double pan_x = 0, pan_y = 0;    // screen offset of image (0, 0) from the canvas origin
    point to_screen(point image) const { return {canvas_x + pan_x + image.x * zoom, canvas_y + pan_y + image.y * zoom}; }
    point to_image(point screen) const {
        return {(screen.x - canvas_x - pan_x) / zoom, (screen.y - canvas_y - pan_y) / zoom};
    }
};

// One answer item of the current prediction, in ORIGINAL pixels.
struct item_view {
    bool has_box = false, has_point = false;
    aff::box box;
    aff::point pt;
    std::string affordance;
    std::optional<rle> mask;  // the prediction's item mask (item_masks[k]), when present
};

// The current sample as /api/sample gave it (docs/review.md).
struct sample_detail {
    std::string id;
    int index = -1;
    int width = 0, height = 0;
    std::string instruction, object, part, affordance;
    bool has_prediction = false, has_response = false;
    std::string response_text;
    aff::response parsed;                 // valid when has_response
    std::string items_source;             // "items" (the prediction's parsed items) | "answer" | ""
    std::string coords;                   // the space items were given in ("original" | "model840")
    std::optional<rle> gt;                // the GT union
    std::vector<rle> pred_masks;          // the prediction's masks (their union is the prediction)
    std::vector<item_view> items;
    bool has_eval = false;
    double iou = 0;
    uint64_t intersection = 0, union_ = 0, gt_area = 0, pred_area = 0;
    bool has_reward = false;
    double reward_total = 0;
    std::vector<std::pair<std::string, std::string>> reward_terms;  // name, value as text
    std::string judge;                    // the row's judge verdict, or the prediction's judge JSON
    std::vector<aff::box> gt_boxes;
    std::vector<aff::point> gt_points;
};

// A decision on its way to the journal.
struct outgoing {
    enum class state { queued, in_flight, acked, failed, rejected };
    decision d;
    state st = state::queued;
    int64_t seq = 0;  // the journal's seq once acked
    std::string error;
    double retry_at_ms = 0;
    int attempts = 0;
};

// The list's filters beyond aff::list_filter (applied after aff::list_select).
struct extra_filter {
    bool reward_set = false;
    double reward_min = 0, reward_max = 1e9;
};

struct frame_stats {
    double last = 0, mean = 0, p95 = 0, max = 0;
    size_t count = 0;
};

// A SAM step: the prompt after one change and the decoder's answer to it.
struct sam_step {
    uint64_t uid = 0;         // identifies the step for its decoder answer
    sam_prompt_input input;   // original pixels
    int user_clicks = 0;      // clicks the user made up to this step (the seed is not one)
    bool has_result = false;
    bool requested = false;
    sam_prompt sent;          // what went to the decoder (frame pixels)
    std::vector<float> low_res;  // C x 256 x 256
    std::vector<float> scores;
    int candidates = 0, chosen = -1;
    std::string error;
    std::optional<rle> grabcut;  // GrabCut's answer (the SAM tool without a SAM model): one candidate
    std::string note;            // what GrabCut did that the user should know, or ""
};

class session {
public:
    session(host& h, session_options opt);
    session(const session&) = delete;
    session& operator=(const session&) = delete;
    ~session();

    // Call once per frame: host.poll(), periodic decision polling, post retries, overlay rebuilds.
    void update();

    // ---- loading -------------------------------------------------------------------------------
    bool ready() const { return info_ok_ && rows_ok_ && decisions_ok_; }
    const std::string& error() const { return error_; }   // a load error ("" none)
    const std::vector<sample_row>& rows() const { return rows_; }
    const std::vector<extent>& row_sizes() const { return sizes_; }
    std::optional<sam_contract> contract() const { return contract_; }
    const std::string& dataset_name() const { return dataset_; }

    // ---- the list ------------------------------------------------------------------------------
    list_filter& filter() { return filter_; }
    extra_filter& filter_extra() { return extra_; }
    void filter_changed() { list_dirty_ = true; }   // call after editing filter() / filter_extra()
    const std::vector<int>& filtered() const;       // indices into rows(), recomputed only when dirty
    size_t decided() const { return state_.decided_count(); }
    review_status status_of(int row) const;
    const review_state& decisions() const { return state_; }
    std::vector<std::string> distinct_objects() const { return distinct(0); }
    std::vector<std::string> distinct_affordances() const { return distinct(1); }
    std::vector<std::string> distinct_judges() const { return distinct(2); }

    // ---- navigation ----------------------------------------------------------------------------
    void open(int row);          // loads a sample (dataset index); leaves any tool
    int current() const { return current_; }
    int position() const;        // the current sample's position in filtered(), -1 when not in it
    void next();                 // the next sample in the filtered order (wraps)
    void prev();
    bool next_undecided();       // the next undecided sample after the current one (wraps); false: none
    const sample_detail* detail() const { return detail_loaded_ ? &detail_ : nullptr; }
    bool loading() const { return current_ >= 0 && !detail_loaded_; }
    const std::string& detail_error() const { return detail_error_; }
    int selection() const { return selection_; }  // -1 whole sample; k answer item k
    void select(int item);
    void cycle_selection();      // whole sample -> item 0 -> ... -> whole sample
    int item_count() const;

    // ---- decisions -----------------------------------------------------------------------------
    // The current value of a target of the current sample (item -1: the whole sample).
    target_state target(int item) const;
    // Sets the selection's verdict (the note in note_buffer(), an existing fixed mask kept); posts at
    // once. Returns false when nothing changed or no sample is open.
    bool decide(verdict v);
    bool set_note(const std::string& note);           // posts the selection with a new note
    bool discard_fix();                               // posts the selection without its fixed mask
    bool undo();                                      // posts the value before this tab's last decision
    bool redo();
    size_t undo_depth() const { return undo_.size(); }
    size_t redo_depth() const { return redo_.size(); }
    std::string& note_buffer() { return note_; }      // the note field of the selection
    int64_t last_seq() const { return last_seq_; }
    size_t pending() const;                           // queued or in flight
    size_t failed() const;                            // failed (retried) or rejected by the server
    // The last failed post ("" once a post succeeds), else the last failed poll.
    const std::string& journal_error() const { return journal_error_.empty() ? poll_error_ : journal_error_; }
    void retry_failed();                              // retries every failed or rejected post now
    const std::deque<outgoing>& outbox() const { return outbox_; }

    // The prediction as shown: the sample's fixed mask, else the union of items (each its fixed mask or
    // its item mask), else the prediction's masks (plus item fixes). Empty RLE when none.
    const rle& shown_prediction() const { return shown_pred_; }

    // ---- tools ---------------------------------------------------------------------------------
    tool current_tool() const { return tool_; }
    void set_tool(tool t);       // entering sam seeds from the selected item's box and point
    std::string sam_unavailable() const;  // "" when SAM (or GrabCut in its place) can run here, else why not
    // True when the SAM tool runs GrabCut (host.h grabcut): the server has no SAM model and the host has
    // GrabCut. Boxes and clicks then go to GrabCut; one candidate per step; mask_source "grabcut".
    bool sam_uses_grabcut() const;
    std::string sam_backend() const;      // "sam" | "sam2" | "grabcut" | "" (none)
    // SAM: clicks and the box in ORIGINAL pixels. Each change queues a decoder run.
    void sam_click(point image_px, bool positive);
    void sam_box(aff::box b);    // replaces the box (corners in any order)
    bool sam_undo();             // drops the last step (Ctrl+Z in the tool)
    void sam_clear();            // back to the seed (or nothing); Esc
    bool sam_pick(int candidate);  // 0-based; false when out of range
    const std::vector<sam_step>& sam_steps() const { return sam_; }
    const sam_step* sam_top() const { return sam_.empty() ? nullptr : &sam_.back(); }
    int sam_clicks() const { return sam_.empty() ? 0 : sam_.back().user_clicks; }
    bool sam_seeded() const { return sam_seed_item_ >= 0; }
    int sam_seed_item() const { return sam_seed_item_; }
    bool sam_busy() const { return sam_in_flight_; }
    const std::string& sam_error() const { return sam_error_; }
    double sam_decode_ms() const { return sam_ms_; }
    sam_frame frame() const;     // the SAM frame of the current sample
    // The brush / eraser (radius in original pixels). Stroke points are in the engine brush's frame
    // (aff/overlay.h): pixel (x, y) is centred at (x, y), i.e. continuous image coordinates - 0.5.
    double& brush_radius() { return brush_radius_; }
    void brush_begin(point image_px);  // starts a stroke (paint with tool brush, erase with eraser)
    void brush_move(point image_px);
    void brush_end();
    bool brush_undo();
    // The edit mask: full size, present only while editing.
    bool editing() const { return edit_.width() > 0; }
    const mask& edit_mask() const { return edit_; }
    int64_t edit_area() const { return edit_area_; }
    std::string edit_source() const;  // "sam", "sam2", "brush", "sam2+brush"...
    // Saves the edit mask for the selection: a decision accept + mask (RLE of the original size) +
    // mask_source. Returns false when there is nothing to save.
    bool save_fix();
    void leave_tool();           // discards the edit, back to the view tool

    // ---- view and overlays ---------------------------------------------------------------------
    view_transform& view() { return view_; }
    const view_transform& view() const { return view_; }
    void set_canvas(float x, float y, float w, float h);  // refits when the canvas first gets a size
    void fit();
    void zoom_at(double factor, point screen);  // keeps the image point under `screen` in place
    void pan(double dx, double dy);
    overlay_modes& overlays() { return overlay_; }
    void overlays_changed() { overlay_dirty_ = true; }
    float& opacity() { return opacity_; }
    const texture& image_texture() const { return image_tex_; }
    uint64_t overlay_texture() const { return overlay_tex_; }
    uint64_t edit_texture() const { return edit_tex_; }
    extent overlay_size() const { return {grid_.tw, grid_.th}; }

    // ---- export --------------------------------------------------------------------------------
    void export_start(const std::string& format);
    bool export_busy() const { return export_busy_; }
    const std::string& export_report() const { return export_report_; }
    const std::string& export_error() const { return export_error_; }

    // ---- frame statistics and state ------------------------------------------------------------
    void frame_tick();           // records host.now_ms() since the last tick
    frame_stats frame_times() const;
    bool& help() { return help_; }
    std::string state_json() const;  // app.h documents the fields

private:
    void load_info();
    void load_rows();
    void load_decisions(bool full);
    void apply_server_lines(const std::string& body, bool full);
    void reapply_outbox();
    void enqueue(decision d);
    void pump_posts();
    void request_detail();
    void on_detail(const http_response& r, int generation);
    void rebuild_shown_prediction();
    void rebuild_overlay();
    void rebuild_edit_overlay();
    std::string sam_model_unavailable() const;  // "" when a SAM model can run, else why not
    void grabcut_start(sam_step& top);
    void sam_push(sam_prompt_input in, int user_clicks);
    void sam_pump();
    void sam_apply_top();
    void ensure_edit_from_selection();
    decision make_decision(int item, const target_state& t) const;
    bool post_target(int item, target_state t);
    std::vector<std::string> distinct(int which) const;
    void free_textures();

    host& host_;
    session_options opt_;
    std::string error_;
    bool info_ok_ = false, rows_ok_ = false, decisions_ok_ = false;
    std::string dataset_;
    std::optional<sam_contract> contract_;
    std::string sam_info_error_;

    std::vector<sample_row> rows_;
    std::vector<extent> sizes_;
    std::unordered_map<std::string, int> index_of_;
    list_filter filter_;
    extra_filter extra_;
    mutable std::vector<int> filtered_;
    mutable bool list_dirty_ = true;

    review_state state_;
    int64_t last_seq_ = 0;
    bool poll_in_flight_ = false;
    double next_poll_ms_ = 0;
    bool resync_ = false;
    std::deque<outgoing> outbox_;
    bool post_in_flight_ = false;
    std::string journal_error_, poll_error_;
    struct undo_entry {
        std::string id;
        int item = -1;
        target_state before, after;
    };
    std::vector<undo_entry> undo_, redo_;

    int current_ = -1;
    int generation_ = 0;
    bool detail_loaded_ = false;
    sample_detail detail_;
    std::string detail_error_;
    int selection_ = -1;
    std::string note_;
    rle shown_pred_;

    tool tool_ = tool::view;
    std::vector<sam_step> sam_;
    int sam_seed_item_ = -1;
    bool sam_in_flight_ = false;
    uint64_t sam_uid_ = 0;
    std::string sam_error_;
    double sam_ms_ = 0;
    bool sam_made_ = false, brush_made_ = false;
    bool sam_made_grabcut_ = false;  // the edit mask came from GrabCut
    mask edit_;
    int64_t edit_area_ = 0;
    double brush_radius_ = 12;
    bool stroke_ = false;
    point stroke_last_;
    std::vector<rle> brush_undo_;

    view_transform view_;
    bool fit_pending_ = true;
    overlay_modes overlay_;
    float opacity_ = 0.5f;
    texture image_tex_;
    int image_generation_ = -1;
    display_grid grid_;
    uint64_t overlay_tex_ = 0, edit_tex_ = 0;
    bool overlay_dirty_ = false, edit_dirty_ = false;
    double edit_upload_ms_ = 0;

    bool export_busy_ = false;
    std::string export_report_, export_error_;

    std::vector<double> frame_ms_;  // ring of the last 120 frame times
    size_t frame_next_ = 0;
    double last_tick_ = -1, last_frame_ = 0;
    bool help_ = false;
    std::shared_ptr<bool> alive_;
};

// Helpers shared with app.cpp and the tests.
std::string url_encode(const std::string& s);
std::string format_number(double v, int decimals);

}  // namespace aff::studio
