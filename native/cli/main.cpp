// affordance - the headless command line of Affordance Studio.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli/commands.h"

int main(int argc, char** argv) {
    CLI::App app{"affordance: evaluate, reward, segment and curate affordance-grounding data (Affordance-R1 style)"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "affordance 0.1.0 (dataset format v1, predictions format v1)");
    int exit_code = 0;
    aff::cli::eval_register(app, exit_code);
    aff::cli::mask_register(app, exit_code);
    aff::cli::reward_register(app, exit_code);
    aff::cli::embed_register(app, exit_code);
    aff::cli::segment_register(app, exit_code);
    aff::cli::derive_register(app, exit_code);
    aff::cli::validate_register(app, exit_code);
    aff::cli::import_register(app, exit_code);
    aff::cli::export_register(app, exit_code);
    aff::cli::review_register(app, exit_code);
    aff::cli::infer_register(app, exit_code);
    aff::cli::judge_register(app, exit_code);
    aff::cli::engine_register(app, exit_code);
    aff::cli::rewrite_register(app, exit_code);
    aff::cli::stats_register(app, exit_code);
    aff::cli::model_register(app, exit_code);
    aff::cli::preprocess_register(app, exit_code);
    aff::cli::tokenize_register(app, exit_code);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    return exit_code;
}
