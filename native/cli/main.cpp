// affordance - the headless command line of Affordance Studio.
//
// Nothing here dies on an uncaught exception: the engine returns errors, and whatever a library still
// throws (std::bad_alloc on a decode too large for this machine, a std::system_error from a thread, ...)
// reaches the handler below, which prints one error line naming the command and exits 1.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <new>
#include <stdexcept>
#include <string>

#include "cli/commands.h"

namespace {

// The subcommand being run ("eval", "mask to-png", ...), for the error line.
std::string command_of(const CLI::App& app) {
    std::string name;
    const CLI::App* a = &app;
    while (true) {
        const auto subs = a->get_subcommands();
        if (subs.empty()) break;
        a = subs.front();
        name += (name.empty() ? "" : " ") + a->get_name();
    }
    return name.empty() ? std::string("affordance") : "affordance " + name;
}

// A hidden command that throws on purpose, so a test can prove the handler works:
// `affordance debug-throw bad_alloc|runtime|other`. Not listed in --help.
void debug_throw_register(CLI::App& app, int& exit_code) {
    auto what = std::make_shared<std::string>();
    CLI::App* c = app.add_subcommand("debug-throw", "Throw an exception (tests the top-level handler)");
    c->group("");  // hidden
    c->add_option("what", *what, "bad_alloc | runtime | other")->required();
    c->callback([what, &exit_code] {
        exit_code = 0;
        if (*what == "bad_alloc") throw std::bad_alloc();
        if (*what == "runtime") throw std::runtime_error("a deliberate test exception");
        throw 42;  // not a std::exception
    });
}

}  // namespace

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
    debug_throw_register(app, exit_code);
    aff::cli::model_register(app, exit_code);
    aff::cli::preprocess_register(app, exit_code);
    aff::cli::tokenize_register(app, exit_code);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr,
                     "error: %s ran out of memory (std::bad_alloc): the input needs more memory than this "
                     "process may use (a mask or image too large for this machine?)\n",
                     command_of(app).c_str());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr,
                     "error: %s stopped on an internal error: %s (please report it with the command line)\n",
                     command_of(app).c_str(), e.what());
        return 1;
    } catch (...) {
        std::fprintf(
            stderr,
            "error: %s stopped on an unknown internal error (please report it with the command line)\n",
            command_of(app).c_str());
        return 1;
    }
    return exit_code;
}
