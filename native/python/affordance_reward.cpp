// affordance_reward - the Affordance-R1 reward as a Python module, built from the same C++ as the CLI.
//
//   import sys; sys.path.insert(0, "build/python")
//   import affordance_reward as ar
//   ar.compute_score(response, solution, "hold")                 # default profile
//   ar.compute_score(response, solution, "hold", profile="reference", vectors="GoogleNews-vectors-negative300.bin")
//   -> {"think_format": 1.0, "answer_format": 3.0, "accuracy": 3.0, "non_repeat": 1.0, "affordance": 1.0,
//       "box_num": 1.0, "total": 10.0, "overall": 10.0, "similarity": "word2vec", "profile": "reference"}
//
// A vector file is loaded once per path and kept (loading GoogleNews takes a while and 3.6 GB).
// Without vectors the default profile uses WordNet when Debian's wordnet-base is installed, else exact
// match; the reference profile uses exact match. The dict says which ("similarity").
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "aff/grpo.h"
#include "aff/reward.h"
#include "io/similarity_io.h"

namespace py = pybind11;

namespace {

std::mutex cache_mutex;
std::map<std::string, std::unique_ptr<aff::word_similarity>> cache;  // path -> backend ("" = WordNet)
bool wordnet_missing = false;

const aff::word_similarity* backend(const std::optional<std::string>& vectors, aff::reward_profile profile) {
    std::lock_guard<std::mutex> lock(cache_mutex);
    if (vectors && !vectors->empty()) {
        auto it = cache.find(*vectors);
        if (it != cache.end()) return it->second.get();
        aff::result<std::unique_ptr<aff::word_similarity>> v = aff::native::similarity_load_vectors(*vectors, nullptr);
        if (!v) throw std::runtime_error(aff::error_string(v.error()));
        return (cache[*vectors] = std::move(v.value())).get();
    }
    if (profile != aff::reward_profile::default_profile || wordnet_missing) return nullptr;
    auto it = cache.find("");
    if (it != cache.end()) return it->second.get();
    aff::result<std::unique_ptr<aff::word_similarity>> w = aff::native::similarity_load_wordnet();
    if (!w) {
        wordnet_missing = true;
        return nullptr;
    }
    return (cache[""] = std::move(w.value())).get();
}

py::dict compute_score(const std::string& predict_str, const std::string& ground_truth, const std::string& aff_name,
                       const std::string& profile, const std::optional<std::string>& vectors) {
    aff::result<aff::reward_profile> p = aff::reward_profile_from_name(profile);
    if (!p) throw py::value_error(p.error().message);
    const aff::word_similarity* sim = backend(vectors, *p);
    aff::reward_breakdown r;
    {
        py::gil_scoped_release release;
        r = aff::reward_score(predict_str, ground_truth, aff_name, *p, aff::reward_config_for(*p), sim);
    }
    py::dict d;
    d["think_format"] = r.think_format;
    d["answer_format"] = r.answer_format;
    d["accuracy"] = r.accuracy;
    d["non_repeat"] = r.non_repeat;
    d["affordance"] = r.affordance;
    d["box_num"] = r.box_num;
    d["total"] = r.total;
    d["overall"] = r.total;  // EasyR1 reads "overall"
    d["similarity"] = r.similarity;
    d["profile"] = aff::reward_profile_name(*p);
    return d;
}

std::vector<double> advantages(const std::vector<double>& rewards, int group_size) {
    aff::result<std::vector<double>> a = aff::grpo_advantages(rewards, group_size);
    if (!a) throw py::value_error(a.error().message);
    return a.value();
}

}  // namespace

PYBIND11_MODULE(affordance_reward, m) {
    m.doc() = "The Affordance-R1 GRPO reward (reference / default / vision-reasoner profiles) from Affordance Studio";
    m.def("compute_score", &compute_score, py::arg("predict_str"), py::arg("ground_truth"), py::arg("aff_name"),
          py::arg("profile") = "default", py::arg("vectors") = py::none(),
          "Reward breakdown of one response: dict of think_format, answer_format, accuracy, non_repeat, affordance, "
          "box_num, total (and overall, the same), similarity, profile. ground_truth is the EasyR1 solution JSON string.");
    m.def("grpo_advantages", &advantages, py::arg("rewards"), py::arg("group_size"),
          "(r - mean) / (std + 1e-6) per group of group_size consecutive rewards, unbiased std.");
    m.attr("__version__") = "0.1.0";
}
