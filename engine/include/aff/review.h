// review.h - review decisions: the journal's lines, the state they replay into, the sample list's
// filters and sorting, and the curated selection an export keeps. Pure functions and values; the
// journal FILE (append, fsync, lock) lives in native/, the UI in shared/.
//
// Format: docs/formats.md "Review decisions journal, version 1". One decision a line, appended to
// DATASET/review/decisions.jsonl; a line SETS one target (a whole sample, or one answer item of it) to
// a verdict, a note and optionally a fixed mask. Replay = the last line per target wins (undo and redo
// are new lines restoring the earlier value; nothing is ever rewritten in place).
//
// Conventions: `item` -1 is the whole sample; k >= 0 is the k-th answer item of the prediction (the
// order of the predictions' `items` / `item_masks`). Masks are COCO RLE of the sample's size. Times are
// milliseconds since the Unix epoch (UTC). `seq` is assigned by the journal writer: 1, 2, 3... in
// file order.
//
//   aff::replay_report rep;
//   aff::review_state st = aff::journal_replay(file_text, &rep);    // never fails; rep lists bad lines
//   aff::decision d; d.id = "mug_handle"; d.v = aff::verdict::accept;
//   std::string line = aff::decision_to_json(d);                   // append line + "\n", fsync
//   st.apply(d);
//   aff::curated c = aff::curate(st.find("mug_handle"), item_masks, union_masks);
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "aff/rle.h"
#include "aff/status.h"

namespace aff {

inline constexpr int review_format_version = 1;

enum class verdict { none, accept, reject, needs_fix };  // none: cleared (undecided)
const char* verdict_name(verdict v);                    // "none" | "accept" | "reject" | "needs_fix"
std::optional<verdict> verdict_parse(std::string_view s);

struct decision {
    int64_t seq = 0;          // assigned by the writer (0 before)
    std::string id;           // sample id
    int item = -1;            // -1 whole sample; k an answer item
    verdict v = verdict::none;
    std::string note;
    std::optional<rle> mask;  // a fixed mask for the target (original size)
    std::string mask_source;  // how it was made: "sam", "sam2", "grabcut", "brush", "" ...
    std::string user;         // who ("" unknown)
    int64_t time_ms = 0;      // when
    std::string client;       // which tab / window wrote it
    std::string extra_json;   // unknown fields, kept verbatim ("" none)
};

// One journal line (no trailing newline), fields in a stable order:
//   {"v":1,"seq":N,"id":"..","item":-1,"verdict":"accept","note":"","mask":{"size":[H,W],"counts":".."},
//    "mask_source":"sam2","user":"","time_ms":T,"client":"tab-x", <extra fields>}
// `mask` only when there is one; extra fields after the known ones (a known name in extra_json is not
// repeated). Invalid UTF-8 in strings is written as U+FFFD.
std::string decision_to_json(const decision& d);
// Never throws. Required: `id` (string or integer), `verdict`. Optional: `v` (1; a newer version is
// `unsupported`), `seq` (>= 0, default 0), `item` (>= -1, default -1), `note`, `mask` (COCO RLE or
// null), `mask_source`, `user`, `time_ms` (integer), `client`. Errors carry the 0-based byte column
// (syntax errors) and the field path ("mask.counts"); the caller adds the file and line.
result<decision> decision_parse(std::string_view line);

// The current value of one target.
struct target_state {
    verdict v = verdict::none;
    std::string note;
    std::optional<rle> mask;
    std::string mask_source, user;
    int64_t seq = 0, time_ms = 0;
};

// What a sample's decisions amount to, for the list and the filters.
enum class review_status { undecided, accepted, rejected, needs_fix, fixed, partial };
const char* review_status_name(review_status s);  // "undecided" | "accepted" | ... | "partial"

// `items` (in status / curate): the prediction's number of answer items when known, -1 when not.
// Rules, in order (docs/formats.md "Curated export"); an item's effective verdict is its own, or the
// sample's when it has none:
//   rejected   the sample's verdict is reject, or every item's effective verdict is reject;
//   fixed      a sample-level fixed mask (accept / needs_fix with a mask), or no pending fix and some
//              kept item has a fixed mask;
//   needs_fix  some target's effective verdict is needs_fix without a fixed mask (work left);
//   partial    the sample has no verdict and some items are decided, others not (or `items` unknown);
//   accepted   the rest with some effective accept; undecided: nothing decided.
struct sample_review {
    target_state sample;                // item -1
    std::map<int, target_state> items;  // item k >= 0 (only decided ones: a cleared item is removed)
    review_status status(int items = -1) const;
};

// A decision that sets (`id`, `item`) back to `t` (undo / redo write one of these); user, time_ms and
// client are left for the writer to fill.
decision decision_restoring(std::string_view id, int item, const target_state& t);

// The replayed journal. apply() is last-writer-wins by target; seq orders (a line with a seq not above
// the last applied one is still applied: the file order is the truth).
class review_state {
public:
    void apply(const decision& d);
    const sample_review* find(std::string_view id) const;          // nullptr when never decided
    review_status status(std::string_view id, int items = -1) const;  // undecided when unknown
    // The current value of one target (a default target_state when undecided).
    target_state target(std::string_view id, int item) const;
    int64_t last_seq() const { return last_seq_; }
    size_t decided_count() const;  // samples whose status is not undecided
    const std::unordered_map<std::string, sample_review>& all() const { return by_id_; }

private:
    std::unordered_map<std::string, sample_review> by_id_;
    int64_t last_seq_ = 0;
};

// Replays journal text (the whole file). A torn LAST line (no newline and unparseable: a writer killed
// mid-line) is ignored and counted in `torn_tail`; any other bad line is skipped and reported with its
// 1-based line number in `problems` (never fatal: a journal is never discarded).
struct replay_report {
    size_t lines = 0, applied = 0;
    bool torn_tail = false;
    size_t valid_bytes = 0;  // the length of the prefix that ends with the last complete line
    std::vector<error> problems;
};
review_state journal_replay(std::string_view text, replay_report* report = nullptr);

// ---- the sample list ----------------------------------------------------------------------------

struct sample_row {
    std::string id, object, part, affordance, instruction, judge;  // judge: a verdict name or ""
    double iou = -1;     // vs GT; < 0 unknown
    double reward = -1;  // total reward; < 0 unknown (rewards are >= 0)
    int items = 0;       // answer items of the prediction
};

enum class sort_key { dataset_order, id, iou, reward, status, object, affordance };
struct list_filter {
    uint32_t statuses = 0;  // bit (1 << int(review_status)); 0 = any
    double iou_min = 0, iou_max = 1;  // applied only when iou_set
    bool iou_set = false;
    std::string object, affordance, judge;  // exact match when not empty
    std::string text;  // substring of id, instruction, object, part or affordance; ASCII letters
                       // match either case, other bytes exactly
    sort_key key = sort_key::dataset_order;
    bool descending = false;
};
// Indices into `rows` that pass the filter, in the requested order (stable: ties keep dataset order
// in both directions; unknown IoU/reward sort last either way; statuses sort in review_status order;
// strings by bytes). A row's status is state.status(id, row.items). An IoU filter drops unknown IoUs.
// Allocations: the index vector, a key vector when sorting, the statuses when filtering / sorting by them.
std::vector<int> list_select(const std::vector<sample_row>& rows, const review_state& state, const list_filter& f);
// The same with the rows' statuses given (one a row, e.g. kept by the UI and updated as decisions
// arrive, instead of one hash lookup a row per call); `statuses` may be empty when neither the filter
// nor the sort uses them.
std::vector<int> list_select(const std::vector<sample_row>& rows, const std::vector<review_status>& statuses,
                             const list_filter& f);
// state.status(row.id, row.items) for every row.
std::vector<review_status> list_statuses(const std::vector<sample_row>& rows, const review_state& state);

// ---- the curated selection (what `affordance export` keeps) ---------------------------------------
//
// Rules (docs/formats.md "Curated export"), with n = item_masks.size() answer items and an item's
// effective verdict its own, or the sample's when it has none:
//  - no decision at all: left out ("undecided");
//  - the sample's own verdict is reject: left out ("rejected");
//  - a sample-level fixed mask (verdict accept or needs_fix with a mask) is the sample's mask, whatever
//    the items say (items = {-1}, fixed);
//  - else each item k < n: accept keeps its fixed mask when it has one, else item_masks[k];
//    needs_fix with a fixed mask keeps that mask; needs_fix without one is a PENDING fix, and a sample
//    with a pending fix is left out ("needs_fix": it still needs work); reject drops the item; none
//    (undecided) leaves the whole sample out ("partial": its review is incomplete);
//  - with n == 0 (no item masks: a prediction without item_masks, or the GT under review), a sample
//    accepted as it is keeps union_masks (items = {-1}); needs_fix without a mask is "needs_fix";
//  - nothing kept (every item rejected, or an empty union) is "rejected" when every item was rejected,
//    else "no_mask"; a kept mask whose union is empty is also "no_mask" (importers refuse empty masks).
// Decisions on items k >= n are ignored.
struct curated {
    bool keep = false;
    std::vector<rle> masks;     // what to export: their union is the curated mask
    std::vector<int> items;     // the items kept (-1 for a sample-level mask or the union)
    bool fixed = false;         // any mask came from a fix
    review_status status = review_status::undecided;
    std::string reason;         // why it is left out: "undecided" | "partial" | "rejected" |
                                // "needs_fix" | "no_mask"; "" when kept
};
// `item_masks` are the prediction's per-item masks (may be empty), `union_masks` its `masks`.
curated curate(const sample_review* r, const std::vector<rle>& item_masks, const std::vector<rle>& union_masks);

}  // namespace aff
