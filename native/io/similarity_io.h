// similarity_io.h - the reward's similarity backends, loaded from files (native only).
#pragma once

#include <memory>
#include <string>
#include <unordered_set>

#include "aff/similarity.h"
#include "aff/status.h"

namespace aff::native {

// A word2vec file (format detected); `keep` limits what is stored (null: everything).
result<std::unique_ptr<word_similarity>> similarity_load_vectors(const std::string& path,
                                                                 const std::unordered_set<std::string>* keep);
// WordNet from Debian's wordnet-base (/usr/share/wordnet); an error when it is not installed.
result<std::unique_ptr<word_similarity>> similarity_load_wordnet();

}  // namespace aff::native
