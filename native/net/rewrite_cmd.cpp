// rewrite_cmd.cpp - `affordance rewrite` (placeholder: being written).
#include <cstdio>
#include "cli/commands.h"
namespace aff::cli {
void rewrite_register(CLI::App& app, int& exit_code) {
    auto* sub = app.add_subcommand("rewrite", "(not built yet)");
    sub->callback([&exit_code] { std::fprintf(stderr, "affordance rewrite: not available in this build\n"); exit_code = 2; });
}
}  // namespace aff::cli
