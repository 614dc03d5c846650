// similarity.h - word similarity for the reward's affordance term.
//
// The reference reward compares the predicted affordance with the GT `aff_name` by the cosine of
// their GoogleNews word2vec vectors, as gensim's KeyedVectors.similarity computes it (both vectors
// unit-normalised in float32, then their dot product), with threshold 0.8. Backends:
//  - word vectors (word_vectors.h): the reference's choice; needs the user's vector file;
//  - WordNet (wordnet.h): Wu-Palmer similarity over Debian's wordnet-base verb and noun data, the
//    default profile's fallback when no vector file is given;
//  - exact: 1 when the strings are equal, else 0: the last resort, and always named as such.
#pragma once

#include <optional>
#include <string_view>

namespace aff {

class word_similarity {
public:
    virtual ~word_similarity() = default;
    // nullopt when a word is unknown to the backend (out of vocabulary): the reference scores 0 then.
    virtual std::optional<double> similarity(std::string_view a, std::string_view b) const = 0;
    // Whether the backend knows the word.
    virtual bool contains(std::string_view word) const = 0;
    // "word2vec", "wordnet" or "exact": written into every output so numbers can be traced.
    virtual const char* name() const = 0;
};

class exact_similarity final : public word_similarity {
public:
    std::optional<double> similarity(std::string_view a, std::string_view b) const override { return a == b ? 1.0 : 0.0; }
    bool contains(std::string_view) const override { return true; }
    const char* name() const override { return "exact"; }
};

}  // namespace aff
