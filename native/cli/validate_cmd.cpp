// `affordance validate`: checks a dataset folder (format v1, docs/formats.md) and prints a summary a
// person can act on: each kind of problem with its count, its first few lines/ids, and what to do.
// The checks are tasks/validate.h; this file prints them. Exit 1 on errors (or a failure), 0 when only
// warnings (or nothing) are found.
#include <cstdio>
#include <memory>

#include "cli/cli.h"
#include "cli/commands.h"
#include "io/files.h"
#include "tasks/validate.h"

namespace aff::cli {

namespace {

struct validate_cli_options {
    tasks::validate_options task;
    std::string json_out;
};

// The summary (on stderr when the JSON goes to stdout).
void validate_print(const tasks::validate_options& o, const tasks::validate_report& r, FILE* sum) {
    std::fprintf(sum, "affordance validate: %s: %lld lines, %zu samples parsed\n", o.data.c_str(),
                 (long long)r.lines, r.samples);
    bool header[2] = {false, false};
    for (const tasks::validate_group& g : r.groups) {
        if (!header[g.error]) {
            std::fprintf(sum, "%s:\n", g.error ? "errors" : "warnings");
            header[g.error] = true;
        }
        std::fprintf(sum, "  %s: %zu\n", g.title.c_str(), g.where.size());
        for (size_t i = 0; i < g.where.size() && int(i) < o.examples; ++i)
            std::fprintf(sum, "    %s\n", g.where[i].c_str());
        if (int64_t(g.where.size()) > o.examples)
            std::fprintf(sum, "    ... and %zu more\n", g.where.size() - size_t(o.examples));
        std::fprintf(sum, "    what to do: %s\n", g.todo.c_str());
    }
    if (r.errors == 0 && r.warnings == 0)
        std::fprintf(sum, "no problems found\n");
    else
        std::fprintf(sum, "%lld error(s), %lld warning(s): %s\n", (long long)r.errors, (long long)r.warnings,
                     r.errors ? "fix the errors before eval/derive (exit 1)" : "usable as it is (exit 0)");
}

int run_validate(const validate_cli_options& co) {
    stderr_progress p;
    result<tasks::validate_report> r = tasks::validate_run(co.task, p);
    if (!r) return 1;
    validate_print(co.task, *r, co.json_out == "-" ? stderr : stdout);
    if (!co.json_out.empty()) {
        const std::string t = r->json.dump(2) + "\n";
        if (co.json_out == "-") {
            std::fputs(t.c_str(), stdout);
        } else if (status w = native::file_write_atomic(co.json_out, t); !w) {
            print_error(w.error());
            return 1;
        }
    }
    return r->errors > 0 ? 1 : 0;
}

}  // namespace

void validate_register(CLI::App& app, int& exit_code) {
    auto co = std::make_shared<validate_cli_options>();
    tasks::validate_options* o = &co->task;
    CLI::App* c = app.add_subcommand(
        "validate", "Check a dataset folder: images, sizes, masks, ids, boxes and points; exit 1 on errors");
    c->add_option("--data", o->data, "Dataset folder (samples.jsonl)")->required();
    c->add_option("--examples", o->examples, "How many examples to print per kind of problem (default 5)");
    c->add_option(
        "--json", co->json_out,
        "Also write the report as JSON to this file ('-' = stdout, the summary then goes to stderr)");
    c->add_option("--threads", o->threads, "Worker threads (default: all cores)");
    c->callback([co, &exit_code] { exit_code = run_validate(*co); });
}

}  // namespace aff::cli
