// progress.h - the one reporter a task talks to: what it would say to a person while it runs (skipped
// input, warnings, notes, progress lines, and the error and hint of a failure), without printing.
//
// Use: a task (native/tasks/<verb>.h) takes a `progress&` and calls emit() with whole lines; the CLI
// passes a stderr_progress (cli/cli.h), which prints them to stderr as they come; an in-process caller
// (the engine loop, the review server, the trainer) passes a progress_capture and reads the lines
// afterwards, or its own subclass.
//
// Conventions: `text` is the exact text a person sees, with its prefix ("skipped: ", "note: ",
// "error: ") and its line end; a status line (kind::status) may start with '\r' to be redrawn in place,
// which a task does only when live() says the reporter is a terminal. A task that fails returns the
// error and has emitted it (kind::error) and its hint (kind::hint) itself, so the reporter's text is the
// whole story; usage_failure() marks a failure caused by an option value (the CLI exits 2, not 1).
#pragma once

#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "aff/status.h"

namespace aff::tasks {

class progress {
  public:
    enum class kind { error, hint, skipped, warning, note, status };

    virtual ~progress() = default;
    virtual void emit(kind k, const std::string& text) = 0;
    // Whether status lines may be redrawn in place ('\r'): true only for a terminal.
    virtual bool live() const { return false; }

    // "error: <file:line: ...> [code]\n", the form every command prints.
    void error(const aff::error& e) { emit(kind::error, "error: " + error_string(e) + "\n"); }
    void skipped(const aff::error& e) { emit(kind::skipped, "skipped: " + error_string(e) + "\n"); }
    // The hint after an error at a line of an input file (none for other errors).
    void load_hint(const aff::error& e) {
        if (e.line > 0) emit(kind::hint, "fix the line, or pass --skip-bad to report bad lines and go on\n");
    }
    void usage_failure() { usage_ = true; }
    bool usage() const { return usage_; }

  private:
    bool usage_ = false;
};

// Keeps every line, in order, for a caller that shows or checks them later (tasks emit from worker
// threads too: emit() is locked).
class progress_capture : public progress {
  public:
    std::vector<std::pair<kind, std::string>> lines;
    void emit(kind k, const std::string& text) override {
        std::lock_guard<std::mutex> lk(mu_);
        lines.emplace_back(k, text);
    }

  private:
    std::mutex mu_;
};

}  // namespace aff::tasks
