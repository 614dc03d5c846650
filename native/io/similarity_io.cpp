#include "io/similarity_io.h"

#include "io/vectors_io.h"

namespace aff::native {

result<std::unique_ptr<word_similarity>> similarity_load_vectors(const std::string& path,
                                                                 const std::unordered_set<std::string>* keep) {
    result<std::unique_ptr<word_vectors>> v = word_vectors_load_file(path, keep);
    if (!v) return v.error();
    return std::unique_ptr<word_similarity>(std::move(v.value()));
}

result<std::unique_ptr<word_similarity>> similarity_load_wordnet() {
    result<std::unique_ptr<wordnet>> w = wordnet_load_default();
    if (!w) return w.error();
    return std::unique_ptr<word_similarity>(std::move(w.value()));
}

}  // namespace aff::native
