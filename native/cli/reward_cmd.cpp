// `affordance reward`: the Affordance-R1 reward of each response in a JSONL file, with its per-term
// breakdown, GRPO group advantages, and a summary.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <unordered_set>

#include "aff/grpo.h"
#include "aff/response.h"
#include "aff/reward.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "io/files.h"
#include "io/similarity_io.h"

namespace aff::cli {

namespace {

struct reward_options {
    std::string in, out, profile = "default", vectors, group_key;
    int group_size = 0;
    bool skip_bad = false, no_wordnet = false;
};

struct row {
    nlohmann::ordered_json line;
    std::string response, solution, aff_name;
    int64_t line_no = 0;
};

error line_error(const std::string& file, int64_t line, errc code, const std::string& msg, const std::string& field) {
    error e = make_error(code, msg, field);
    e.file = file;
    e.line = line;
    return e;
}

int run_reward(const reward_options& o) {
    result<reward_profile> prof = reward_profile_from_name(o.profile);
    if (!prof) {
        print_error(prof.error());
        return 2;
    }
    result<std::string> text = native::file_read(o.in);
    if (!text) {
        print_error(text.error());
        return 1;
    }
    std::vector<row> rows;
    error failure;
    bool failed = false;
    int64_t skipped = 0;
    native::for_each_line(*text, [&](int64_t n, std::string_view l) {
        row r;
        r.line_no = n;
        r.line = nlohmann::ordered_json::parse(l, nullptr, false);
        std::optional<error> bad;
        if (r.line.is_discarded() || !r.line.is_object()) {
            bad = line_error(o.in, n, errc::parse_error, "not a JSON object line", "");
        } else if (!r.line.contains("response") || !r.line["response"].is_string()) {
            bad = line_error(o.in, n, errc::missing_field, "needs a string 'response' (the raw model output)", "response");
        } else if (!r.line.contains("solution")) {
            bad = line_error(o.in, n, errc::missing_field,
                             "needs 'solution', the EasyR1 JSON string of [{\"bbox_2d\": [...], \"point_2d\": [...]}]", "solution");
        } else {
            r.response = r.line["response"].get<std::string>();
            const auto& sol = r.line["solution"];
            r.solution = sol.is_string() ? sol.get<std::string>() : sol.dump();  // a JSON list is accepted as is
            if (r.line.contains("aff_name") && r.line["aff_name"].is_string()) r.aff_name = r.line["aff_name"].get<std::string>();
        }
        if (bad) {
            if (!o.skip_bad) {
                failure = *bad;
                failed = true;
                return false;
            }
            std::fprintf(stderr, "skipped: %s\n", error_string(*bad).c_str());
            ++skipped;
            return true;
        }
        rows.push_back(std::move(r));
        return true;
    });
    if (failed) {
        print_error(failure);
        std::fprintf(stderr, "fix the line, or pass --skip-bad to report bad lines and go on\n");
        return 1;
    }

    // The similarity backend. With a vector file, only the words this input uses are kept.
    std::unique_ptr<word_similarity> sim;
    if (!o.vectors.empty()) {
        std::unordered_set<std::string> keep;
        for (const row& r : rows) {
            keep.insert(r.aff_name);
            keep.insert(reward_label_normalise(r.aff_name));
            response resp = response_parse(r.response);
            for (const answer_item& it : resp.parsed.items)
                if (it.affordance_ok) {
                    keep.insert(it.affordance);
                    keep.insert(reward_label_normalise(it.affordance));
                }
        }
        auto t0 = std::chrono::steady_clock::now();
        result<std::unique_ptr<word_similarity>> v = native::similarity_load_vectors(o.vectors, &keep);
        if (!v) {
            print_error(v.error());
            return 1;
        }
        double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "vectors: %s loaded in %.2f s (%zu of the words this input uses)\n", o.vectors.c_str(), secs, keep.size());
        sim = std::move(v.value());
    } else if (*prof == reward_profile::default_profile && !o.no_wordnet) {
        result<std::unique_ptr<word_similarity>> w = native::similarity_load_wordnet();
        if (w) {
            sim = std::move(w.value());
        } else {
            std::fprintf(stderr, "note: %s; the affordance term uses exact match\n", w.error().message.c_str());
        }
    }
    const char* sim_name = sim ? sim->name() : "exact";
    if (*prof == reward_profile::reference && o.vectors.empty())
        std::fprintf(stderr, "note: reference profile without --vectors: the affordance term uses exact string match, "
                             "not the published word2vec cosine\n");

    const reward_config cfg = reward_config_for(*prof);
    std::vector<reward_breakdown> scores(rows.size());
    for (size_t i = 0; i < rows.size(); ++i)
        scores[i] = reward_score(rows[i].response, rows[i].solution, rows[i].aff_name, *prof, cfg, sim.get());

    // Group advantages.
    std::vector<double> adv;
    if (o.group_size > 0 || !o.group_key.empty()) {
        std::vector<double> totals;
        for (const auto& s : scores) totals.push_back(s.total);
        if (!o.group_key.empty()) {
            std::vector<std::string> keys;
            for (const row& r : rows) {
                auto it = r.line.find(o.group_key);
                keys.push_back(it == r.line.end() ? std::string() : (it->is_string() ? it->get<std::string>() : it->dump()));
            }
            adv = grpo_advantages_by_key(totals, keys);
        } else {
            result<std::vector<double>> a = grpo_advantages(totals, o.group_size);
            if (!a) {
                error e = a.error();
                e.file = o.in;
                print_error(e);
                return 1;
            }
            adv = std::move(a.value());
        }
    }

    std::string out;
    double sums[7] = {};
    int64_t think_fail = 0, answer_fail = 0;
    for (size_t i = 0; i < rows.size(); ++i) {
        const reward_breakdown& s = scores[i];
        nlohmann::ordered_json rw;
        rw["think_format"] = s.think_format;
        rw["answer_format"] = s.answer_format;
        rw["accuracy"] = s.accuracy;
        rw["non_repeat"] = s.non_repeat;
        rw["affordance"] = s.affordance;
        rw["box_num"] = s.box_num;
        rw["total"] = s.total;
        nlohmann::ordered_json line = rows[i].line;
        line["rewards"] = rw;
        line["reward_profile"] = reward_profile_name(*prof);
        line["similarity"] = s.similarity;
        if (!s.notes.empty()) line["reward_notes"] = s.notes;
        if (!adv.empty()) line["advantage"] = adv[i];
        out += line.dump();
        out += '\n';
        const double v[7] = {s.think_format, s.answer_format, s.accuracy, s.non_repeat, s.affordance, s.box_num, s.total};
        for (int k = 0; k < 7; ++k) sums[k] += v[k];
        think_fail += s.think_format == 0;
        answer_fail += s.predicted_items < 0;
    }
    status w = native::file_write_atomic(o.out, out);
    if (!w) {
        print_error(w.error());
        return 1;
    }
    const double n = rows.empty() ? 1.0 : double(rows.size());
    std::fprintf(stderr, "affordance reward: %zu responses, profile %s, similarity %s%s\n", rows.size(),
                 reward_profile_name(*prof), sim_name, skipped ? " (some lines skipped)" : "");
    const char* names[7] = {"think_format", "answer_format", "accuracy", "non_repeat", "affordance", "box_num", "total"};
    for (int k = 0; k < 7; ++k) std::fprintf(stderr, "  mean %-13s %.4f\n", names[k], sums[k] / n);
    std::fprintf(stderr, "  format failures: think %.1f%%, no parseable answer %.1f%%\n", 100.0 * double(think_fail) / n,
                 100.0 * double(answer_fail) / n);
    return 0;
}

}  // namespace

void reward_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<reward_options>();
    CLI::App* c = app.add_subcommand("reward", "Score responses with the Affordance-R1 GRPO reward, term by term");
    c->add_option("--in", o->in, "JSONL with response, solution (EasyR1 JSON string) and aff_name per line; other fields are kept")
        ->required();
    c->add_option("--out", o->out, "JSONL to write: each input line plus rewards{...}, advantage")->required();
    c->add_option("--profile", o->profile, "reference (aff_r1.py bit for bit), default (quirks fixed), vision-reasoner")
        ->check(CLI::IsMember({"reference", "default", "vision-reasoner"}));
    c->add_option("--vectors", o->vectors, "word2vec file (text or binary, e.g. GoogleNews-vectors-negative300.bin)");
    c->add_flag("--no-wordnet", o->no_wordnet, "Default profile: use exact match instead of WordNet when no --vectors");
    c->add_option("--group-size", o->group_size, "GRPO groups of N consecutive lines: writes 'advantage'");
    c->add_option("--group-key", o->group_key, "GRPO groups by this field's value (e.g. the prompt id) instead");
    c->add_flag("--skip-bad", o->skip_bad, "Report bad lines and go on instead of failing");
    c->callback([o, &exit_code] { exit_code = run_reward(*o); });
}

}  // namespace aff::cli
