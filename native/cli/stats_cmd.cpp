// `affordance stats`: the paper's dataset figures (ReasonAff: word frequencies of the instructions
// and the distribution of instruction lengths), per split and against the original instructions.
//
//   affordance stats --data DIR --out OUT [--original DIR2] [--top 30] [--keep-stopwords]
//
// Series: one per split of DIR's `instruction`; one per split of `original_instruction` when samples
// carry it (the rewrite command keeps the pre-rewrite text there); one per split of DIR2's
// `instruction` with --original. Samples whose text is empty are left out of that series and counted.
// Outputs (atomic writes; format "affordance-stats" version 1, docs/engine-prompts.md):
//   OUT/stats.json      counts and length statistics per series, the top words per source
//   OUT/words.csv       source,rank,word,count,share
//   OUT/words.svg       bar chart of the top words (one panel per source)
//   OUT/lengths.svg     one violin (Gaussian KDE, Scott bandwidth) with a box (quartiles, median,
//                       min/max whiskers, mean dot) per series
// Words: ASCII lower-cased; a word is a maximal run of [a-z0-9'_-] or non-ASCII bytes, with '_- cut from
// both ends; an instruction's length is its number of words. Stop words (english@1 below) are left out of
// the frequency tables unless --keep-stopwords; lengths always count every word.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/files.h"

namespace aff::cli {

namespace {

using ojson = nlohmann::ordered_json;

struct stats_options {
    std::string data, out, original;
    int top = 30;
    bool keep_stopwords = false;
};

// A small English stop-word list (articles, pronouns, auxiliaries, prepositions, conjunctions).
const char* const k_stopwords[] = {
    "a",      "about", "above", "after",   "again",   "all",     "am",     "an",    "and",   "any",
    "are",    "as",    "at",    "be",      "because", "been",    "before", "being", "below", "between",
    "both",   "but",   "by",    "can",     "could",   "did",     "do",     "does",  "doing", "down",
    "during", "each",  "few",   "for",     "from",    "further", "had",    "has",   "have",  "having",
    "he",     "her",   "here",  "hers",    "him",     "his",     "how",    "i",     "i'd",   "i'll",
    "i'm",    "i've",  "if",    "in",      "into",    "is",      "it",     "it's",  "its",   "itself",
    "just",   "me",    "more",  "most",    "my",      "myself",  "no",     "nor",   "not",   "now",
    "of",     "off",   "on",    "once",    "only",    "or",      "other",  "our",   "ours",  "out",
    "over",   "own",   "same",  "she",     "should",  "so",      "some",   "such",  "than",  "that",
    "the",    "their", "them",  "then",    "there",   "these",   "they",   "this",  "those", "through",
    "to",     "too",   "under", "until",   "up",      "very",    "was",    "we",    "were",  "what",
    "when",   "where", "which", "while",   "who",     "whom",    "why",    "will",  "with",  "would",
    "you",    "your",  "yours", "yourself"};
constexpr const char* k_stopwords_name = "english@1";

bool word_byte(unsigned char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '\'' || c == '_' || c == '-' || c >= 0x80;
}

std::vector<std::string> words_of(std::string_view text) {
    std::string s(text);
    for (char& c : s)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    std::vector<std::string> out;
    size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && !word_byte(static_cast<unsigned char>(s[i]))) ++i;
        size_t j = i;
        while (j < s.size() && word_byte(static_cast<unsigned char>(s[j]))) ++j;
        size_t b = i, e = j;
        auto edge = [](char c) { return c == '\'' || c == '_' || c == '-'; };
        while (b < e && edge(s[b])) ++b;
        while (e > b && edge(s[e - 1])) --e;
        if (e > b) out.emplace_back(s.substr(b, e - b));
        i = j;
    }
    return out;
}

struct series {
    std::string name, source, split;
    std::vector<double> lengths;  // words per instruction
    int64_t missing = 0;          // samples with an empty text for this source
};

struct length_stats {
    double mean = 0, std = 0, min = 0, q1 = 0, median = 0, q3 = 0, max = 0;
};

// numpy.percentile's default ("linear") interpolation on sorted data.
double percentile(const std::vector<double>& sorted, double p) {
    if (sorted.empty()) return 0;
    const double h = (double(sorted.size()) - 1.0) * p;
    const size_t lo = size_t(std::floor(h));
    const size_t hi = std::min(lo + 1, sorted.size() - 1);
    return sorted[lo] + (h - double(lo)) * (sorted[hi] - sorted[lo]);
}

length_stats describe(std::vector<double> v) {
    length_stats s;
    if (v.empty()) return s;
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (double x : v) sum += x;
    s.mean = sum / double(v.size());
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(ss / double(v.size()));  // population (numpy's default ddof=0)
    s.min = v.front();
    s.max = v.back();
    s.q1 = percentile(v, 0.25);
    s.median = percentile(v, 0.5);
    s.q3 = percentile(v, 0.75);
    return s;
}

std::string xml_escape(std::string_view s) {
    std::string o;
    for (char c : s) {
        switch (c) {
            case '&':
                o += "&amp;";
                break;
            case '<':
                o += "&lt;";
                break;
            case '>':
                o += "&gt;";
                break;
            case '"':
                o += "&quot;";
                break;
            case '\'':
                o += "&apos;";
                break;
            default:
                if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
                    o += ' ';
                else
                    o += c;
        }
    }
    return o;
}

std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string o = "\"";
    for (char c : s) {
        if (c == '"') o += '"';
        o += c;
    }
    return o + "\"";
}

std::string num(double v, int prec = 2) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", prec, v);
    return buf;
}

const char* source_colour(const std::string& source) {
    if (source == "instruction") return "#4c72b0";
    if (source == "original_instruction") return "#dd8452";
    return "#55a868";
}

// "Nice" tick step for an axis of length `range` with about `n` ticks.
double nice_step(double range, int n) {
    if (range <= 0) return 1;
    const double raw = range / n;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (raw <= m * mag) return std::max(1.0, m * mag);
    return std::max(1.0, 10 * mag);
}

std::string lengths_svg(const std::vector<series>& ser, const std::vector<length_stats>& st) {
    const int slot = 130, left = 60, top = 40, plot_h = 300, bottom = 70;
    const int width = left + slot * int(std::max<size_t>(ser.size(), 1)) + 20;
    const int height = top + plot_h + bottom;
    double ymax = 1;
    for (const auto& s : st) ymax = std::max(ymax, s.max);
    const double step = nice_step(ymax, 6);
    ymax = std::ceil(ymax / step) * step;
    auto Y = [&](double v) { return top + plot_h - v / ymax * plot_h; };
    std::string o;
    o += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    o += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) + "\" height=\"" +
         std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) + " " + std::to_string(height) +
         "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    o += "<title>Instruction length (words) per series</title>\n";
    o += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    o += "<text x=\"" + std::to_string(width / 2) +
         "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">Instruction length (words)</text>\n";
    // Axis and grid.
    o += "<g class=\"axis\" stroke=\"#999\">\n";
    for (double v = 0; v <= ymax + 1e-9; v += step) {
        o += "<line x1=\"" + std::to_string(left) + "\" x2=\"" + std::to_string(width - 10) + "\" y1=\"" +
             num(Y(v)) + "\" y2=\"" + num(Y(v)) + "\" stroke=\"#eee\"/>\n";
        o += "<text x=\"" + std::to_string(left - 6) + "\" y=\"" + num(Y(v) + 4) +
             "\" text-anchor=\"end\" stroke=\"none\" fill=\"#333\">" + num(v, 0) + "</text>\n";
    }
    o += "<line x1=\"" + std::to_string(left) + "\" x2=\"" + std::to_string(left) + "\" y1=\"" + num(Y(0)) +
         "\" y2=\"" + num(Y(ymax)) + "\"/>\n</g>\n";
    for (size_t i = 0; i < ser.size(); ++i) {
        const series& s = ser[i];
        const length_stats& d = st[i];
        const double cx = left + slot * (double(i) + 0.5);
        const char* colour = source_colour(s.source);
        o += "<g class=\"series\" data-name=\"" + xml_escape(s.name) + "\" data-source=\"" +
             xml_escape(s.source) + "\" data-count=\"" + std::to_string(s.lengths.size()) + "\">\n";
        // Violin: Gaussian KDE with Scott's bandwidth (n^-1/5 * sample std), cut at min/max.
        std::string path;
        if (s.lengths.size() >= 2 && d.max > d.min) {
            double mean = d.mean, ss = 0;
            for (double x : s.lengths) ss += (x - mean) * (x - mean);
            const double sd = std::sqrt(ss / double(s.lengths.size() - 1));
            const double bw = std::max(1e-6, sd * std::pow(double(s.lengths.size()), -0.2));
            const int n = 48;
            std::vector<double> dens(n + 1);
            double peak = 0;
            for (int k = 0; k <= n; ++k) {
                const double y = d.min + (d.max - d.min) * k / n;
                double acc = 0;
                for (double x : s.lengths) acc += std::exp(-0.5 * ((y - x) / bw) * ((y - x) / bw));
                dens[size_t(k)] = acc;
                peak = std::max(peak, acc);
            }
            const double half = slot * 0.4;
            for (int k = 0; k <= n; ++k) {
                const double y = d.min + (d.max - d.min) * k / n;
                path +=
                    (k == 0 ? "M" : "L") + num(cx + half * dens[size_t(k)] / peak) + "," + num(Y(y)) + " ";
            }
            for (int k = n; k >= 0; --k) {
                const double y = d.min + (d.max - d.min) * k / n;
                path += "L" + num(cx - half * dens[size_t(k)] / peak) + "," + num(Y(y)) + " ";
            }
            path += "Z";
        } else {  // a single value: a flat violin
            path = "M" + num(cx - slot * 0.4) + "," + num(Y(d.median)) + " L" + num(cx + slot * 0.4) + "," +
                   num(Y(d.median)) + " Z";
        }
        o += "<path class=\"violin\" d=\"" + path + "\" fill=\"" + colour +
             "\" fill-opacity=\"0.35\" stroke=\"" + colour + "\"/>\n";
        const double bw = 14;
        o += "<line class=\"whisker\" x1=\"" + num(cx) + "\" x2=\"" + num(cx) + "\" y1=\"" + num(Y(d.min)) +
             "\" y2=\"" + num(Y(d.max)) + "\" stroke=\"#333\"/>\n";
        o += "<rect class=\"box\" x=\"" + num(cx - bw / 2) + "\" y=\"" + num(Y(d.q3)) + "\" width=\"" +
             num(bw) + "\" height=\"" + num(std::max(0.5, Y(d.q1) - Y(d.q3))) +
             "\" fill=\"white\" stroke=\"#333\"/>\n";
        o += "<line class=\"median\" x1=\"" + num(cx - bw / 2) + "\" x2=\"" + num(cx + bw / 2) + "\" y1=\"" +
             num(Y(d.median)) + "\" y2=\"" + num(Y(d.median)) + "\" stroke=\"#c00\" stroke-width=\"2\"/>\n";
        o += "<circle class=\"mean\" cx=\"" + num(cx) + "\" cy=\"" + num(Y(d.mean)) +
             "\" r=\"3\" fill=\"#333\"/>\n";
        o += "<text x=\"" + num(cx) + "\" y=\"" + std::to_string(top + plot_h + 18) +
             "\" text-anchor=\"middle\">" + xml_escape(s.name) + "</text>\n";
        o += "<text x=\"" + num(cx) + "\" y=\"" + std::to_string(top + plot_h + 34) +
             "\" text-anchor=\"middle\" fill=\"#666\">n=" + std::to_string(s.lengths.size()) + ", median " +
             num(d.median, 1) + "</text>\n";
        o += "</g>\n";
    }
    o += "</svg>\n";
    return o;
}

struct word_table {
    std::string source;
    int64_t total = 0;  // word tokens counted (stop words excluded unless kept)
    std::vector<std::pair<std::string, int64_t>> top;
};

std::string words_svg(const std::vector<word_table>& tables) {
    const int panel_w = 420, label_w = 130, bar_max = 230, row = 18, top = 50;
    size_t rows = 1;
    for (const auto& t : tables) rows = std::max(rows, t.top.size());
    const int width = 20 + panel_w * int(std::max<size_t>(tables.size(), 1));
    const int height = top + int(rows) * row + 30;
    std::string o;
    o += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    o += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) + "\" height=\"" +
         std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) + " " + std::to_string(height) +
         "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    o += "<title>Most frequent instruction words</title>\n";
    o += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    for (size_t p = 0; p < tables.size(); ++p) {
        const word_table& t = tables[p];
        const int x0 = 10 + panel_w * int(p);
        const int64_t peak = t.top.empty() ? 1 : t.top.front().second;
        o += "<g class=\"words\" data-source=\"" + xml_escape(t.source) + "\">\n";
        o += "<text x=\"" + std::to_string(x0) +
             "\" y=\"24\" font-size=\"14\">Top words: " + xml_escape(t.source) + " (" +
             std::to_string(t.total) + " words)</text>\n";
        for (size_t i = 0; i < t.top.size(); ++i) {
            const double y = top + double(i) * row;
            const double len = bar_max * double(t.top[i].second) / double(peak);
            o += "<text x=\"" + std::to_string(x0 + label_w - 6) + "\" y=\"" + num(y + 12) +
                 "\" text-anchor=\"end\">" + xml_escape(t.top[i].first) + "</text>\n";
            o += "<rect class=\"bar\" x=\"" + std::to_string(x0 + label_w) + "\" y=\"" + num(y + 2) +
                 "\" width=\"" + num(std::max(1.0, len)) + "\" height=\"" + std::to_string(row - 4) +
                 "\" fill=\"" + source_colour(t.source) + "\"/>\n";
            o += "<text x=\"" + num(x0 + label_w + len + 4) + "\" y=\"" + num(y + 12) + "\" fill=\"#333\">" +
                 std::to_string(t.top[i].second) + "</text>\n";
        }
        o += "</g>\n";
    }
    o += "</svg>\n";
    return o;
}

int run_stats(const stats_options& o) {
    if (o.top < 1) {
        std::fprintf(stderr, "error: --top must be >= 1, got %d\n", o.top);
        return 2;
    }
    auto ds = native::dataset_load(o.data);
    if (!ds) {
        std::fprintf(stderr, "error: %s\n", error_string(ds.error()).c_str());
        return 1;
    }
    std::optional<native::dataset> orig;
    if (!o.original.empty()) {
        auto od = native::dataset_load(o.original);
        if (!od) {
            std::fprintf(stderr, "error: --original: %s\n", error_string(od.error()).c_str());
            return 1;
        }
        orig = std::move(od.value());
    }
    std::set<std::string> stop;
    if (!o.keep_stopwords)
        for (const char* w : k_stopwords) stop.insert(w);

    std::map<std::pair<int, std::string>, series> by;  // (source order, split) -> series
    const char* const source_names[] = {"instruction", "original_instruction", "original_dataset"};
    std::map<std::string, std::unordered_map<std::string, int64_t>> counts;  // source -> word -> count
    std::map<std::string, int64_t> totals;
    auto add = [&](int src, const std::string& split_in, const std::string& text) {
        const std::string split = split_in.empty() ? "unsplit" : split_in;
        series& s = by[{src, split}];
        if (s.name.empty()) {
            s.source = source_names[src];
            s.split = split;
            s.name = src == 0 ? split : src == 1 ? split + " (original)" : "original: " + split;
        }
        std::vector<std::string> w = words_of(text);
        if (w.empty()) {
            ++s.missing;
            return;
        }
        s.lengths.push_back(double(w.size()));
        auto& c = counts[s.source];
        for (const auto& x : w) {
            if (stop.count(x)) continue;
            ++c[x];
            ++totals[s.source];
        }
    };
    int64_t with_original = 0, bad_extra = 0;
    for (const sample& smp : ds->samples) {
        add(0, smp.split, smp.instruction);
        if (smp.extra_json.empty()) continue;
        ojson extra = ojson::parse(smp.extra_json, nullptr, false);
        if (extra.is_discarded() || !extra.is_object()) {
            ++bad_extra;
            continue;
        }
        auto it = extra.find("original_instruction");
        if (it == extra.end()) continue;
        if (!it->is_string()) {
            std::fprintf(stderr, "warning: sample %s: original_instruction is not a string; ignored\n",
                         smp.id.c_str());
            continue;
        }
        ++with_original;
        add(1, smp.split, it->get<std::string>());
    }
    if (orig)
        for (const sample& smp : orig->samples) add(2, smp.split, smp.instruction);

    std::vector<series> ser;
    for (auto& [k, s] : by)
        if (!s.lengths.empty() || s.missing > 0) ser.push_back(std::move(s));
    std::vector<length_stats> st;
    for (const auto& s : ser) st.push_back(describe(s.lengths));

    std::vector<word_table> tables;
    for (const char* src : source_names) {
        auto it = counts.find(src);
        if (it == counts.end()) continue;
        word_table t;
        t.source = src;
        t.total = totals[src];
        std::vector<std::pair<std::string, int64_t>> all(it->second.begin(), it->second.end());
        // Count descending, then the word ascending (byte order): a stable, documented tie rule.
        std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
            return a.second != b.second ? a.second > b.second : a.first < b.first;
        });
        if (all.size() > size_t(o.top)) all.resize(size_t(o.top));
        t.top = std::move(all);
        tables.push_back(std::move(t));
    }

    if (auto s = native::make_dirs(o.out); !s) {
        std::fprintf(stderr, "error: --out %s: %s\n", o.out.c_str(), error_string(s.error()).c_str());
        return 1;
    }
    ojson j;
    j["format"] = "affordance-stats";
    j["version"] = 1;
    j["data"] = o.data;
    j["original"] = o.original.empty() ? ojson(nullptr) : ojson(o.original);
    j["samples"] = ds->samples.size();
    j["samples_with_original_instruction"] = with_original;
    j["tokenizer"] = "ascii-lower; words = runs of [a-z0-9'_-] or non-ASCII bytes, '_- cut at both ends";
    j["stopwords"] = o.keep_stopwords ? ojson("kept") : ojson(k_stopwords_name);
    j["stopword_list"] = ojson::array();
    for (const std::string& w : stop) j["stopword_list"].push_back(w);
    j["top"] = o.top;
    ojson js = ojson::array();
    for (size_t i = 0; i < ser.size(); ++i) {
        const length_stats& d = st[i];
        ojson e;
        e["name"] = ser[i].name;
        e["source"] = ser[i].source;
        e["split"] = ser[i].split;
        e["count"] = ser[i].lengths.size();
        e["missing"] = ser[i].missing;
        e["length"] = {{"mean", d.mean},     {"std", d.std}, {"min", d.min}, {"q1", d.q1},
                       {"median", d.median}, {"q3", d.q3},   {"max", d.max}};
        js.push_back(std::move(e));
    }
    j["series"] = std::move(js);
    ojson jt = ojson::array();
    std::string csv = "source,rank,word,count,share\n";
    for (const auto& t : tables) {
        ojson e;
        e["source"] = t.source;
        e["total"] = t.total;
        ojson w = ojson::array();
        for (size_t i = 0; i < t.top.size(); ++i) {
            w.push_back({{"word", t.top[i].first}, {"count", t.top[i].second}});
            csv += t.source + "," + std::to_string(i + 1) + "," + csv_field(t.top[i].first) + "," +
                   std::to_string(t.top[i].second) + "," +
                   num(t.total ? double(t.top[i].second) / double(t.total) : 0.0, 6) + "\n";
        }
        e["words"] = std::move(w);
        jt.push_back(std::move(e));
    }
    j["top_words"] = std::move(jt);

    const std::string files[][2] = {
        {"stats.json", j.dump(2, ' ', false, ojson::error_handler_t::replace) + "\n"},
        {"words.csv", csv},
        {"words.svg", words_svg(tables)},
        {"lengths.svg", lengths_svg(ser, st)},
    };
    for (const auto& f : files) {
        const std::string path = native::path_join(o.out, f[0]);
        if (auto s = native::file_write_atomic(path, f[1]); !s) {
            std::fprintf(stderr, "error: %s: %s\n", path.c_str(), error_string(s.error()).c_str());
            return 1;
        }
    }
    std::fprintf(stderr, "affordance stats: %zu samples, %zu series -> %s\n", ds->samples.size(), ser.size(),
                 o.out.c_str());
    for (size_t i = 0; i < ser.size(); ++i)
        std::fprintf(stderr, "  %-28s n=%-6zu mean %.2f median %.1f [q1 %.1f, q3 %.1f] words\n",
                     ser[i].name.c_str(), ser[i].lengths.size(), st[i].mean, st[i].median, st[i].q1,
                     st[i].q3);
    if (bad_extra)
        std::fprintf(stderr, "warning: %lld samples had unreadable extra fields\n", (long long)bad_extra);
    return 0;
}

}  // namespace

void stats_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<stats_options>();
    CLI::App* c = app.add_subcommand(
        "stats",
        "Dataset figures: instruction word frequencies and length distributions per split, vs original");
    c->add_option("--data", o->data, "Dataset folder (samples.jsonl)")->required();
    c->add_option("--out", o->out, "Output folder (stats.json, words.csv, words.svg, lengths.svg)")
        ->required();
    c->add_option("--original", o->original,
                  "A second dataset folder whose instructions are compared as 'original: <split>'");
    c->add_option("--top", o->top, "How many words in the frequency tables (default 30)");
    c->add_flag("--keep-stopwords", o->keep_stopwords, "Count stop words in the frequency tables too");
    c->callback([o, &exit_code] { exit_code = run_stats(*o); });
}

}  // namespace aff::cli
