// journal.h - the review decisions journal on disk: DATASET/review/decisions.jsonl (docs/formats.md
// "Review decisions journal"), append-only, one decision a line, shared safely by several writers.
//
//   auto j = aff::native::review_journal_open("my-dataset");      // creates my-dataset/review/
//   std::vector<aff::decision> ds = {...};
//   aff::status s = (*j)->append(ds);        // seqs assigned into ds; durable (fsynced) when s is ok
//   std::vector<aff::native::journal_line> news = (*j)->since(41);
//
// Every append takes an exclusive flock(2) on the file, first reads what other writers (another server
// on the same dataset) appended since we last looked, cuts an unacknowledged torn tail (a writer killed
// mid-line: no newline, not a decision), numbers the new lines last+1, last+2, ..., writes them with ONE
// write(2) and fsyncs before unlocking. The caller answers its client only after append returned ok, so
// an acknowledged decision is on disk. Readers never take the lock: they consume complete lines only.
// Bad lines (not a decision) are skipped and reported, never discarded: the file is never rewritten.
// All member functions are thread-safe.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "aff/review.h"
#include "aff/status.h"

namespace aff::native {

struct journal_line {
    int64_t seq = 0;
    std::string text;  // the line as it is in the file, without the newline
};

class review_journal {
public:
    ~review_journal();
    review_journal(const review_journal&) = delete;
    review_journal& operator=(const review_journal&) = delete;

    const std::string& path() const { return path_; }
    // Appends `ds` (their seq fields are overwritten with the assigned numbers). io_error naming the file
    // when the write or the fsync fails; nothing of the batch is then left in the file.
    status append(std::vector<decision>& ds);
    // Picks up complete lines other writers appended since we last looked (cheap when none: one fstat).
    status refresh();
    int64_t last_seq() const;
    size_t size() const;                               // lines known
    std::vector<journal_line> since(int64_t seq) const;  // lines with seq > `seq`, in file order
    // Runs fn on the replayed state under the journal's lock (keep it short).
    void with_state(const std::function<void(const review_state&)>& fn) const;
    // What opening found: the replay report (lines, torn tail, bad lines with their line numbers).
    const replay_report& open_report() const { return opened_; }
    // Bad lines met after opening (another writer's), as "PATH:LINE: message".
    std::vector<std::string> later_problems() const;

private:
    friend result<std::unique_ptr<review_journal>> review_journal_open(const std::string& dataset_dir);
    review_journal() = default;
    status absorb(bool locked);  // mu_ held

    mutable std::mutex mu_;
    int fd_ = -1;
    std::string path_;
    uint64_t known_ = 0;       // bytes consumed; always the end of a complete line
    int64_t known_lines_ = 0;  // physical lines consumed (for line numbers in messages)
    std::vector<journal_line> lines_;
    review_state state_;
    int64_t last_seq_ = 0;
    replay_report opened_;
    std::vector<std::string> later_problems_;
};

// Opens (creating DIR/review/ and the file when missing) and replays the journal with aff::journal_replay.
result<std::unique_ptr<review_journal>> review_journal_open(const std::string& dataset_dir);

}  // namespace aff::native
