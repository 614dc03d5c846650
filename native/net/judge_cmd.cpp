// judge_cmd.cpp - `affordance judge` (placeholder: being written).
#include <cstdio>
#include "cli/commands.h"
namespace aff::cli {
void judge_register(CLI::App& app, int& exit_code) {
    auto* sub = app.add_subcommand("judge", "(not built yet)");
    sub->callback([&exit_code] { std::fprintf(stderr, "affordance judge: not available in this build\n"); exit_code = 2; });
}
}  // namespace aff::cli
