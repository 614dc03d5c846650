// wordnet.cpp - Princeton WordNet 3.0 database files (wndb(5WN)) and NLTK's Wu-Palmer similarity.
//
// ref: wndb(5WN) (Debian wordnet-base, /usr/share/man/man5/wndb.5WN.gz) for the file formats;
// NLTK 3.8 nltk/corpus/reader/wordnet.py (Synset.wup_similarity, lowest_common_hypernyms,
// _shortest_hypernym_paths, shortest_path_distance, min_depth, max_depth, the canonical synset name
// built in _synset_from_pos_and_line) for the similarity. The convention is spelled out in wordnet.h.
#include "aff/wordnet.h"

#include <algorithm>
#include <cstdio>
#include <limits>

namespace aff {

namespace {

constexpr const char* kRootName = "*ROOT*";

struct line_reader {
    std::string_view text;
    size_t pos = 0;
    int64_t number = 0;
    // The next line without its '\n' (and a trailing '\r'); false at the end.
    bool next(std::string_view& line) {
        if (pos >= text.size()) return false;
        size_t e = text.find('\n', pos);
        if (e == std::string_view::npos) e = text.size();
        line = text.substr(pos, e - pos);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos = e + 1;
        ++number;
        return true;
    }
};

struct tokens {
    std::string_view line;
    size_t pos = 0;
    bool next(std::string_view& t) {
        while (pos < line.size() && line[pos] == ' ') ++pos;
        if (pos >= line.size()) return false;
        size_t e = line.find(' ', pos);
        if (e == std::string_view::npos) e = line.size();
        t = line.substr(pos, e - pos);
        pos = e;
        return true;
    }
};

bool parse_uint(std::string_view t, int base, uint64_t& out) {
    if (t.empty() || t.size() > 12) return false;
    uint64_t v = 0;
    for (char c : t) {
        int d;
        if (c >= '0' && c <= '9')
            d = c - '0';
        else if (base == 16 && c >= 'a' && c <= 'f')
            d = c - 'a' + 10;
        else if (base == 16 && c >= 'A' && c <= 'F')
            d = c - 'A' + 10;
        else
            return false;
        v = v * uint64_t(base) + uint64_t(d);
    }
    out = v;
    return true;
}

error file_error(const char* file, int64_t line, const std::string& what) {
    error e = make_error(errc::parse_error,
                         what +
                             ": not a WordNet 3.0 database file, or a damaged one; reinstall Debian's "
                             "wordnet-base (tools/setup.sh)");
    e.file = file;
    e.line = line;
    return e;
}

std::string lower_ascii(std::string_view s) {
    std::string out(s);
    for (char& c : out)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return out;
}

struct pending_synset {
    uint64_t offset = 0;
    std::string first_lemma;
    std::vector<uint64_t> hypernym_offsets;
};

// Parses one data file into `out`; pos 0 verb ('v'), 1 noun ('n').
status parse_data(std::string_view text, int pos, const char* file, std::vector<pending_synset>& out) {
    const char want = pos == 0 ? 'v' : 'n';
    line_reader lines{text};
    std::string_view line;
    while (lines.next(line)) {
        if (line.empty() || line[0] == ' ') continue;  // the license header: lines begin with two spaces
        tokens tk{line};
        std::string_view t;
        pending_synset s;
        auto bad = [&](const std::string& what) { return file_error(file, lines.number, what); };
        if (!tk.next(t) || !parse_uint(t, 10, s.offset)) return bad("expected a synset offset");
        if (!tk.next(t)) return bad("expected lex_filenum");
        if (!tk.next(t) || t.size() != 1) return bad("expected ss_type");
        if (t[0] != want)
            return bad(std::string("ss_type '") + t[0] + "' in a " + (pos == 0 ? "verb" : "noun") +
                       " data file (are the files swapped?)");
        uint64_t w_cnt = 0;
        if (!tk.next(t) || !parse_uint(t, 16, w_cnt) || w_cnt == 0) return bad("expected w_cnt (hex, > 0)");
        for (uint64_t i = 0; i < w_cnt; ++i) {
            std::string_view word, lex_id;
            if (!tk.next(word) || !tk.next(lex_id)) return bad("fewer words than w_cnt");
            if (i == 0) {
                // Drop an adjective's syntactic marker "(a)" as NLTK does; lower-case the name.
                const size_t paren = word.find('(');
                if (paren != std::string_view::npos && word.back() == ')') word = word.substr(0, paren);
                s.first_lemma = lower_ascii(word);
            }
        }
        uint64_t p_cnt = 0;
        if (!tk.next(t) || !parse_uint(t, 10, p_cnt)) return bad("expected p_cnt");
        for (uint64_t i = 0; i < p_cnt; ++i) {
            std::string_view sym, off, ppos, st;
            uint64_t o = 0;
            if (!tk.next(sym) || !tk.next(off) || !tk.next(ppos) || !tk.next(st) || !parse_uint(off, 10, o) ||
                ppos.size() != 1)
                return bad("pointer " + std::to_string(i + 1) + " of " + std::to_string(p_cnt) +
                           " is incomplete");
            // Hypernyms and instance hypernyms (only nouns have '@i' in WordNet 3.0).
            if ((sym == "@" || sym == "@i") && ppos[0] == want) s.hypernym_offsets.push_back(o);
        }
        out.push_back(std::move(s));
    }
    return ok();
}

}  // namespace

result<std::unique_ptr<wordnet>> wordnet::load(std::string_view index_verb, std::string_view data_verb,
                                               std::string_view index_noun, std::string_view data_noun) {
    auto wn = std::make_unique<wordnet>();
    const char* data_files[2] = {"data.verb", "data.noun"};
    const char* index_files[2] = {"index.verb", "index.noun"};
    const std::string_view data_text[2] = {data_verb, data_noun};
    const std::string_view index_text[2] = {index_verb, index_noun};
    std::unordered_map<uint64_t, size_t> by_offset[2];
    std::vector<pending_synset> pending[2];

    for (int pos = 0; pos < 2; ++pos) {
        status st = parse_data(data_text[pos], pos, data_files[pos], pending[pos]);
        if (!st) return st.error();
        if (pending[pos].empty()) {
            error e =
                make_error(errc::parse_error, std::string("no synsets in ") + data_files[pos] +
                                                  ": is it the right file? Reinstall Debian's wordnet-base");
            e.file = data_files[pos];
            return e;
        }
        for (const pending_synset& p : pending[pos]) {
            if (!by_offset[pos].emplace(p.offset, wn->synsets_.size()).second) {
                error e = make_error(errc::parse_error, "synset offset " + std::to_string(p.offset) +
                                                            " appears twice: a damaged data file");
                e.file = data_files[pos];
                return e;
            }
            synset s;
            s.pos = pos;
            wn->synsets_.push_back(std::move(s));
        }
    }
    // Hypernym pointers, resolved.
    {
        size_t i = 0;
        for (int pos = 0; pos < 2; ++pos) {
            for (const pending_synset& p : pending[pos]) {
                for (uint64_t o : p.hypernym_offsets) {
                    auto it = by_offset[pos].find(o);
                    if (it == by_offset[pos].end()) {
                        error e =
                            make_error(errc::parse_error,
                                       "synset " + std::to_string(p.offset) + " points to a hypernym " +
                                           std::to_string(o) + " that " + data_files[pos] +
                                           " lacks: a damaged data file; reinstall Debian's wordnet-base");
                        e.file = data_files[pos];
                        return e;
                    }
                    wn->synsets_[i].hypernyms.push_back(it->second);
                }
                ++i;
            }
        }
    }
    // Index files: lemma -> synsets, in the file's (sense) order.
    for (int pos = 0; pos < 2; ++pos) {
        auto& map = pos == 0 ? wn->verbs_ : wn->nouns_;
        const char want = pos == 0 ? 'v' : 'n';
        line_reader lines{index_text[pos]};
        std::string_view line;
        while (lines.next(line)) {
            if (line.empty() || line[0] == ' ') continue;
            auto bad = [&](const std::string& what) {
                return file_error(index_files[pos], lines.number, what);
            };
            tokens tk{line};
            std::string_view lemma, t;
            uint64_t synset_cnt = 0, p_cnt = 0;
            if (!tk.next(lemma)) return bad("expected a lemma");
            if (!tk.next(t) || t.size() != 1 || t[0] != want)
                return bad(std::string("expected pos '") + want + "' (are the files swapped?)");
            if (!tk.next(t) || !parse_uint(t, 10, synset_cnt) || synset_cnt == 0)
                return bad("expected synset_cnt");
            if (!tk.next(t) || !parse_uint(t, 10, p_cnt)) return bad("expected p_cnt");
            for (uint64_t i = 0; i < p_cnt; ++i)
                if (!tk.next(t)) return bad("fewer pointer symbols than p_cnt");
            if (!tk.next(t) || !tk.next(t)) return bad("expected sense_cnt and tagsense_cnt");
            std::vector<size_t> senses;
            for (uint64_t i = 0; i < synset_cnt; ++i) {
                uint64_t o = 0;
                if (!tk.next(t) || !parse_uint(t, 10, o)) return bad("fewer synset offsets than synset_cnt");
                auto it = by_offset[pos].find(o);
                if (it == by_offset[pos].end())
                    return bad("synset offset " + std::to_string(o) + " is not in " + data_files[pos]);
                senses.push_back(it->second);
            }
            if (tk.next(t)) return bad("more synset offsets than synset_cnt");
            map[std::string(lemma)] = std::move(senses);
        }
        if (map.empty()) {
            error e =
                make_error(errc::parse_error, std::string("no lemmas in ") + index_files[pos] +
                                                  ": is it the right file? Reinstall Debian's wordnet-base");
            e.file = index_files[pos];
            return e;
        }
    }
    // Canonical names: first lemma, pos, its sense number in the index.
    {
        size_t i = 0;
        for (int pos = 0; pos < 2; ++pos) {
            const auto& map = pos == 0 ? wn->verbs_ : wn->nouns_;
            for (const pending_synset& p : pending[pos]) {
                int sense = 0;
                auto it = map.find(p.first_lemma);
                if (it != map.end()) {
                    auto f = std::find(it->second.begin(), it->second.end(), i);
                    if (f != it->second.end()) sense = int(f - it->second.begin()) + 1;
                }
                char num[16];
                std::snprintf(num, sizeof num, "%02d", sense);
                wn->synsets_[i].name = p.first_lemma + (pos == 0 ? ".v." : ".n.") + num;
                wn->by_name_.emplace(wn->synsets_[i].name, i);
                ++i;
            }
        }
    }
    // min_depth and max_depth: iterative post-order walk; an edge back into the current walk (a cycle)
    // is ignored.
    {
        const size_t n = wn->synsets_.size();
        std::vector<uint8_t> state(n, 0);              // 0 new, 1 on the walk, 2 done
        std::vector<std::pair<size_t, size_t>> stack;  // (synset, next hypernym to visit)
        for (size_t start = 0; start < n; ++start) {
            if (state[start]) continue;
            stack.push_back({start, 0});
            state[start] = 1;
            while (!stack.empty()) {
                auto& [s, k] = stack.back();
                synset& ss = wn->synsets_[s];
                if (k < ss.hypernyms.size()) {
                    const size_t h = ss.hypernyms[k++];
                    if (state[h] == 0) {
                        state[h] = 1;
                        stack.push_back({h, 0});
                    }
                    continue;
                }
                int lo = std::numeric_limits<int>::max(), hi = -1;
                for (size_t h : ss.hypernyms) {
                    if (state[h] != 2) continue;  // a cycle edge
                    lo = std::min(lo, wn->synsets_[h].min_depth);
                    hi = std::max(hi, wn->synsets_[h].max_depth);
                }
                ss.min_depth = hi < 0 ? 0 : lo + 1;
                ss.max_depth = hi < 0 ? 0 : hi + 1;
                state[s] = 2;
                stack.pop_back();
            }
        }
    }
    return wn;
}

int wordnet::min_depth(size_t s) const {
    return s == root ? 0 : synsets_[s].min_depth;
}
int wordnet::max_depth(size_t s) const {
    return s == root ? 0 : synsets_[s].max_depth;
}
const std::string& wordnet::name_of(size_t s) const {
    static const std::string root_name = kRootName;
    return s == root ? root_name : synsets_[s].name;
}

std::vector<std::pair<size_t, int>> wordnet::ancestors(size_t s) const {
    std::vector<std::pair<size_t, int>> out;
    if (s == root) {
        out.push_back({root, 0});
        return out;
    }
    // Breadth-first: the first visit of a synset is at its shortest distance.
    out.push_back({s, 0});
    for (size_t head = 0; head < out.size(); ++head) {
        const auto [x, d] = out[head];
        for (size_t h : synsets_[x].hypernyms) {
            bool seen = false;
            for (const auto& p : out)
                if (p.first == h) {
                    seen = true;
                    break;
                }
            if (!seen) out.push_back({h, d + 1});
        }
    }
    if (synsets_[s].pos == 0) {
        int far = 0;
        for (const auto& p : out) far = std::max(far, p.second);
        out.push_back({root, far + 1});
    }
    std::sort(out.begin(), out.end());  // by synset index; *ROOT* (size_t(-1)) last
    return out;
}

namespace {
using anc = std::vector<std::pair<size_t, int>>;

// Shortest path from x to y through a common ancestor: min over z of d(x, z) + d(y, z).
int shortest_through_common(const anc& ax, const anc& ay) {
    int best = std::numeric_limits<int>::max();
    size_t i = 0, j = 0;
    while (i < ax.size() && j < ay.size()) {
        if (ax[i].first < ay[j].first)
            ++i;
        else if (ay[j].first < ax[i].first)
            ++j;
        else {
            best = std::min(best, ax[i].second + ay[j].second);
            ++i;
            ++j;
        }
    }
    return best;
}
}  // namespace

double wordnet::wup(size_t s1, const anc& a1, size_t s2, const anc& a2) const {
    // Common ancestors with the largest min_depth; the LCS is s1 among them, else the first by name.
    int best_depth = -1;
    size_t lcs = 0;
    bool have = false, s1_in = false;
    size_t i = 0, j = 0;
    std::vector<size_t> common;
    while (i < a1.size() && j < a2.size()) {
        if (a1[i].first < a2[j].first)
            ++i;
        else if (a2[j].first < a1[i].first)
            ++j;
        else {
            common.push_back(a1[i].first);
            ++i;
            ++j;
        }
    }
    if (common.empty()) return -1.0;  // NLTK: None (cannot happen with WordNet 3.0 nouns or verbs)
    for (size_t c : common) best_depth = std::max(best_depth, min_depth(c));
    for (size_t c : common) {
        if (min_depth(c) != best_depth) continue;
        if (c == s1) s1_in = true;
        if (!have || name_of(c) < name_of(lcs)) lcs = c;
        have = true;
    }
    if (s1_in) lcs = s1;
    const int depth = max_depth(lcs) + 1;
    const anc al = ancestors(lcs);
    const int len1 = s1 == lcs ? 0 : shortest_through_common(a1, al);
    const int len2 = s2 == lcs ? 0 : shortest_through_common(a2, al);
    return 2.0 * depth / double(len1 + len2 + 2 * depth);
}

std::vector<std::string> wordnet::sense_names(std::string_view lemma, int pos) const {
    std::vector<std::string> out;
    const auto& map = pos == 0 ? verbs_ : nouns_;
    auto it = map.find(std::string(lemma));
    if (it == map.end()) return out;
    for (size_t s : it->second) out.push_back(synsets_[s].name);
    return out;
}

std::optional<double> wordnet::synset_similarity(std::string_view name1, std::string_view name2) const {
    auto i1 = by_name_.find(std::string(name1));
    auto i2 = by_name_.find(std::string(name2));
    if (i1 == by_name_.end() || i2 == by_name_.end()) return std::nullopt;
    const size_t s1 = i1->second, s2 = i2->second;
    if (synsets_[s1].pos != synsets_[s2].pos) return std::nullopt;
    const double v = wup(s1, ancestors(s1), s2, ancestors(s2));
    if (v < 0) return std::nullopt;
    return v;
}

const std::string* wordnet::resolve(std::string_view word, std::string& storage) const {
    storage.assign(word.data(), word.size());
    for (char& c : storage) {
        if (c >= 'A' && c <= 'Z')
            c = char(c - 'A' + 'a');
        else if (c == ' ')
            c = '_';
    }
    if (verbs_.count(storage) || nouns_.count(storage)) return &storage;
    const size_t u = storage.find('_');
    if (u == std::string::npos || u == 0) return nullptr;
    storage.resize(u);
    if (verbs_.count(storage) || nouns_.count(storage)) return &storage;
    return nullptr;
}

bool wordnet::contains(std::string_view word) const {
    std::string storage;
    return resolve(word, storage) != nullptr;
}

std::optional<double> wordnet::lemma_similarity(const std::string& a, const std::string& b) const {
    // The best Wu-Palmer score over the senses the two words share a part of speech in: verbs and
    // nouns both count ("grasp" and "hold" meet as verbs at 2/3 but share the noun synset clasp.n.02).
    auto best_over = [&](const std::vector<size_t>& sa, const std::vector<size_t>& sb) {
        std::vector<anc> aa, ab;
        aa.reserve(sa.size());
        ab.reserve(sb.size());
        for (size_t s : sa) aa.push_back(ancestors(s));
        for (size_t s : sb) ab.push_back(ancestors(s));
        double best = 0.0;
        for (size_t i = 0; i < sa.size(); ++i) {
            for (size_t j = 0; j < sb.size(); ++j) {
                best = std::max(best, wup(sa[i], aa[i], sb[j], ab[j]));
                best = std::max(best, wup(sb[j], ab[j], sa[i], aa[i]));
                if (best >= 1.0) return best;
            }
        }
        return best;
    };
    double best = 0.0;
    auto va = verbs_.find(a), vb = verbs_.find(b);
    if (va != verbs_.end() && vb != verbs_.end()) best = best_over(va->second, vb->second);
    if (best >= 1.0) return best;
    auto na = nouns_.find(a), nb = nouns_.find(b);
    if (na != nouns_.end() && nb != nouns_.end()) best = std::max(best, best_over(na->second, nb->second));
    return best;  // 0 when the words share no part of speech
}

std::optional<double> wordnet::similarity(std::string_view a, std::string_view b) const {
    std::string sa, sb;
    const std::string* ra = resolve(a, sa);
    const std::string* rb = resolve(b, sb);
    if (!ra || !rb) return std::nullopt;
    return lemma_similarity(*ra, *rb);
}

}  // namespace aff
