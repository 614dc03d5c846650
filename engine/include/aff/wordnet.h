// wordnet.h - WordNet similarity (Wu-Palmer) from the Princeton WordNet 3.0 data files that Debian's
// wordnet-base package installs in /usr/share/wordnet (index.verb, data.verb, index.noun, data.noun).
//
// The default reward profile uses it when no word2vec file is given. Wu-Palmer similarity of two
// words = the maximum over their synset pairs of the same part of speech (verbs and nouns) of
// 2 * depth(lcs) / (depth(a) + depth(b)), with depths counted from a root that all roots of a part of
// speech share (NLTK's convention for verbs). Multi-word labels use '_' ("cut_with"); when a label is
// not in WordNet its first '_'-separated word is tried ("cut_with" -> "cut").
//
// Exactly (ref: NLTK 3.8 nltk/corpus/reader/wordnet.py, Synset.wup_similarity with its defaults
// simulate_root=True and use_min_depth=True; reproduced to the last bit, checked against NLTK 3.8 on
// Debian's files):
//  - Words: ASCII letters lower-cased, ' ' -> '_', looked up in index.verb and index.noun as they are
//    (no morphological reduction: "held" is not "hold"). A word found in neither is replaced by its
//    text before the first '_'; if that is not found either the word is unknown (similarity nullopt).
//  - Part of speech: verb pairs (when both words have verb senses) and noun pairs (when both have noun
//    senses) both count, and the best wins; the similarity is 0 when they share no part of speech.
//    (Ours, not NLTK's, which compares one synset pair: affordance labels are verbs that WordNet often
//    also files as nouns, e.g. "grasp" and "hold" share the noun synset clasp.n.02 but meet only at 2/3
//    as verbs.)
//  - A synset's hypernyms are its '@' pointers plus its '@i' ones (instance hypernyms: only nouns have them).
//    min_depth / max_depth(s) = 0 for a synset without hypernyms, else 1 + the min / max over them.
//    d(s, x) = the shortest number of hypernym edges from s up to its ancestor x (d(s, s) = 0).
//  - Verbs get a simulated root *ROOT* above everything: an ancestor of every verb synset s with
//    d(s, *ROOT*) = 1 + max over s's ancestors x of d(s, x), and min_depth = max_depth = 0 (the same
//    depth as the real roots: NLTK's fake root does not shift depths). Nouns have one real root,
//    entity.n.01, and no simulated one.
//  - wup(s1, s2), ordered: C = common ancestors (each synset is its own ancestor, *ROOT* included for
//    verbs); L = the members of C with the largest min_depth; the LCS is s1 if s1 is in L, else the
//    first of L by synset name ("*ROOT*" sorts before every real name "lemma.pos.NN", which NLTK builds
//    from the synset's first lemma and its sense number in index.<pos>). D = max_depth(LCS) + 1 (1 for
//    *ROOT*); len_i = the shortest path from s_i to the LCS through a common ancestor, i.e.
//    min over x of d(s_i, x) + d(LCS, x), or 0 when s_i is the LCS; wup = 2 D / (len_1 + len_2 + 2 D).
//    Consequences: two synsets whose deepest shared ancestor is a verb root r (not s1 itself) meet at
//    *ROOT*, not at r; and wup is not symmetric ("hold, take hold" -> "grasp, hold on": 2/3; the other
//    way round 2/5).
//  - Word similarity = the maximum of wup over all ordered pairs, both orders (so it is symmetric).
//  - A hypernym cycle (none in WordNet 3.0) is cut where a depth walk meets it again.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "aff/similarity.h"
#include "aff/status.h"

namespace aff {

class wordnet final : public word_similarity {
public:
    std::optional<double> similarity(std::string_view a, std::string_view b) const override;
    bool contains(std::string_view word) const override;
    const char* name() const override { return "wordnet"; }
    size_t synset_count() const { return synsets_.size(); }

    // Parses the index and data files' text (the caller reads them; the engine opens no files).
    static result<std::unique_ptr<wordnet>> load(std::string_view index_verb, std::string_view data_verb,
                                                 std::string_view index_noun, std::string_view data_noun);

    // Exposed for tests and tools: the canonical name ("hold.v.02") of a word's senses, in the order of
    // index.<pos> (pos 0 verb, 1 noun); empty when the lemma is absent (no normalisation here).
    std::vector<std::string> sense_names(std::string_view lemma, int pos) const;
    // wup of two senses given by name, in this order (NLTK's Synset.wup_similarity); nullopt when a
    // name is unknown or the parts of speech differ.
    std::optional<double> synset_similarity(std::string_view name1, std::string_view name2) const;

private:
    struct synset {
        std::vector<size_t> hypernyms;  // indices into synsets_ ('@', and '@i' for nouns)
        int pos = 0;                    // 0 verb, 1 noun
        int min_depth = 0, max_depth = 0;
        std::string name;  // NLTK's canonical name, e.g. "hold.v.02"
    };
    static constexpr size_t root = size_t(-1);  // the simulated verb root *ROOT*
    std::vector<synset> synsets_;
    std::unordered_map<std::string, std::vector<size_t>> verbs_, nouns_;  // lemma -> synsets
    std::unordered_map<std::string, size_t> by_name_;
    // (synset, shortest distance) for s and all its ancestors, sorted by synset index; for verbs also
    // (*ROOT*, 1 + the largest distance), last. ancestors(root) is {(root, 0)}.
    std::vector<std::pair<size_t, int>> ancestors(size_t s) const;
    int min_depth(size_t s) const;
    int max_depth(size_t s) const;
    const std::string& name_of(size_t s) const;
    double wup(size_t s1, const std::vector<std::pair<size_t, int>>& a1, size_t s2,
               const std::vector<std::pair<size_t, int>>& a2) const;
    std::optional<double> lemma_similarity(const std::string& a, const std::string& b) const;
    // The lemma a word resolves to (normalised, first-word fallback), or nullptr when unknown.
    const std::string* resolve(std::string_view word, std::string& storage) const;
};

}  // namespace aff
