// wordnet.h - WordNet similarity (Wu-Palmer) from the Princeton WordNet 3.0 data files that Debian's
// wordnet-base package installs in /usr/share/wordnet (index.verb, data.verb, index.noun, data.noun).
//
// The default reward profile uses it when no word2vec file is given. Wu-Palmer similarity of two
// words = the maximum over their synset pairs (same part of speech, verbs first, then nouns) of
// 2 * depth(lcs) / (depth(a) + depth(b)), with depths counted from a root that all roots of a part of
// speech share (NLTK's convention for verbs). Multi-word labels use '_' ("cut_with"); when a label is
// not in WordNet its first '_'-separated word is tried ("cut_with" -> "cut").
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

private:
    struct synset {
        std::vector<size_t> hypernyms;  // indices into synsets_
        int pos = 0;                    // 0 verb, 1 noun
    };
    std::vector<synset> synsets_;
    std::unordered_map<std::string, std::vector<size_t>> verbs_, nouns_;  // lemma -> synsets
    mutable std::unordered_map<size_t, std::vector<std::pair<size_t, int>>> ancestor_cache_;
    std::vector<std::pair<size_t, int>> ancestors(size_t s) const;  // (synset, distance) incl. itself
    int max_depth(size_t s) const;
    std::optional<double> lemma_similarity(const std::string& a, const std::string& b) const;
};

}  // namespace aff
