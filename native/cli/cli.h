// cli.h - the pieces every `affordance` command shares: printing an error, JSON numbers, the exit code
// of a failed task, and the stderr reporter that turns a task's progress (tasks/progress.h) into the lines a
// person sees.
//
// Use: a command file (cli/<verb>_cmd.cpp) registers its CLI11 options, fills the task's options, runs
// the task with a stderr_progress, prints the report, and returns the exit code (task_exit_code()).
#pragma once

#include <cstdio>
#include <string>

#include "aff/status.h"
#include "tasks/json_num.h"
#include "tasks/progress.h"

namespace aff::tasks {
struct eval_options;
struct eval_report;
struct segment_options;
struct segment_report;
}  // namespace aff::tasks

namespace aff::cli {

using tasks::json_num;  // tasks/json_num.h

// "error: <error_string>" on stderr.
void print_error(const error& e);

// Prints each line of a task to stderr as it comes; live() when stderr is a terminal.
class stderr_progress : public tasks::progress {
  public:
    stderr_progress();
    void emit(kind k, const std::string& text) override;
    bool live() const override { return tty_; }

  private:
    bool tty_ = false;
};

// What `affordance eval` / `affordance segment` print after their task (cli/eval_cmd.cpp,
// cli/segment_cmd.cpp); the engine loop prints the same after running the tasks in-process.
void eval_print_report(const tasks::eval_options& o, const tasks::eval_report& r);
void segment_print_summary(const tasks::segment_options& o, const tasks::segment_report& r);

// The exit code of a failed task: 2 for a usage failure (an option value), else 1.
inline int task_exit_code(const tasks::progress& p) {
    return p.usage() ? 2 : 1;
}

}  // namespace aff::cli
