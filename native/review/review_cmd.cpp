// review_cmd.cpp - `affordance review` (placeholder: being written).
#include <cstdio>
#include "cli/commands.h"
namespace aff::cli {
void review_register(CLI::App& app, int& exit_code) {
    auto* sub = app.add_subcommand("review", "(not built yet)");
    sub->callback([&exit_code] { std::fprintf(stderr, "affordance review: not available in this build\n"); exit_code = 2; });
}
}  // namespace aff::cli
