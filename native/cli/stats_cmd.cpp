// stats_cmd.cpp - `affordance stats` (placeholder: being written).
#include <cstdio>
#include "cli/commands.h"
namespace aff::cli {
void stats_register(CLI::App& app, int& exit_code) {
    auto* sub = app.add_subcommand("stats", "(not built yet)");
    sub->callback([&exit_code] { std::fprintf(stderr, "affordance stats: not available in this build\n"); exit_code = 2; });
}
}  // namespace aff::cli
