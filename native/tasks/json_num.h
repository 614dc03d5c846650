// json_num.h - json_num(v): an integral value as a JSON integer (3.0 is written 3), any other value
// (fractions, inf, nan, beyond +-9e15) as the double; the number form every output file uses.
#pragma once

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>

namespace aff::tasks {

inline nlohmann::ordered_json json_num(double v) {
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9e15) return int64_t(v);
    return v;
}

}  // namespace aff::tasks
