// engine_cmd.cpp - `affordance engine` (placeholder: being written).
#include <cstdio>
#include "cli/commands.h"
namespace aff::cli {
void engine_register(CLI::App& app, int& exit_code) {
    auto* sub = app.add_subcommand("engine", "(not built yet)");
    sub->callback([&exit_code] { std::fprintf(stderr, "affordance engine: not available in this build\n"); exit_code = 2; });
}
}  // namespace aff::cli
