// infer_cmd.cpp - `affordance infer` (placeholder: being written).
#include <cstdio>
#include "cli/commands.h"
namespace aff::cli {
void infer_register(CLI::App& app, int& exit_code) {
    auto* sub = app.add_subcommand("infer", "(not built yet)");
    sub->callback([&exit_code] { std::fprintf(stderr, "affordance infer: not available in this build\n"); exit_code = 2; });
}
}  // namespace aff::cli
