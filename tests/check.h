// check.h - the project's minimal test harness (same source natively and under node as wasm).
//
//   TEST(rle_roundtrip) { CHECK_EQ(aff::rle_to_string(r), "52203"); CHECK_NEAR(x, 0.35, 1e-12); }
//   int main(int argc, char** argv) { return aff_test::run_all(argc, argv); }  // or AFF_TEST_MAIN()
//
// Each TEST is one case; a failed CHECK reports file:line and continues the case. The run ends with
// the line "N passed, N failed" and exits non-zero when anything failed. No exceptions used.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

namespace aff_test {

struct test_case {
    const char* name;
    void (*fn)();
};
inline std::vector<test_case>& registry() {
    static std::vector<test_case> r;
    return r;
}
inline int& failures_in_case() {
    static int n = 0;
    return n;
}
struct registrar {
    registrar(const char* name, void (*fn)()) { registry().push_back({name, fn}); }
};

template <class T>
std::string show(const T& v) {
    std::ostringstream os;
    if constexpr (requires { os << v; }) {
        os.precision(17);
        os << v;
    } else {
        os << "<value>";
    }
    return os.str();
}

inline void fail(const char* file, int line, const std::string& what) {
    std::printf("  FAILED %s:%d: %s\n", file, line, what.c_str());
    ++failures_in_case();
}

inline int run_all(int argc, char** argv) {
    const char* filter = argc > 1 ? argv[1] : nullptr;
    int passed = 0, failed = 0;
    for (const auto& t : registry()) {
        if (filter && !std::strstr(t.name, filter)) continue;
        failures_in_case() = 0;
        t.fn();
        if (failures_in_case() == 0) {
            ++passed;
        } else {
            ++failed;
            std::printf("FAIL %s\n", t.name);
        }
    }
    std::printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 && passed > 0 ? 0 : 1;
}

}  // namespace aff_test

#define AFF_TEST_CAT2(a, b) a##b
#define AFF_TEST_CAT(a, b) AFF_TEST_CAT2(a, b)
#define TEST(name)                                                                   \
    static void AFF_TEST_CAT(test_fn_, name)();                                      \
    static aff_test::registrar AFF_TEST_CAT(test_reg_, name)(#name, &AFF_TEST_CAT(test_fn_, name)); \
    static void AFF_TEST_CAT(test_fn_, name)()

#define CHECK(cond)                                                    \
    do {                                                               \
        if (!(cond)) aff_test::fail(__FILE__, __LINE__, "CHECK(" #cond ")"); \
    } while (0)

#define CHECK_EQ(a, b)                                                                         \
    do {                                                                                       \
        const auto& aff_a_ = (a);                                                              \
        const auto& aff_b_ = (b);                                                              \
        if (!(aff_a_ == aff_b_))                                                               \
            aff_test::fail(__FILE__, __LINE__,                                                 \
                           std::string(#a " == " #b ": ") + aff_test::show(aff_a_) + " vs " +  \
                               aff_test::show(aff_b_));                                        \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                                     \
    do {                                                                                          \
        const double aff_a_ = double(a), aff_b_ = double(b);                                      \
        if (!(std::fabs(aff_a_ - aff_b_) <= (tol)))                                               \
            aff_test::fail(__FILE__, __LINE__,                                                    \
                           std::string(#a " ~= " #b ": ") + aff_test::show(aff_a_) + " vs " +     \
                               aff_test::show(aff_b_) + " (tol " + aff_test::show(double(tol)) + ")"); \
    } while (0)

// Stops the case when the condition fails (e.g. before dereferencing a result).
#define REQUIRE(cond)                                                           \
    do {                                                                        \
        if (!(cond)) {                                                          \
            aff_test::fail(__FILE__, __LINE__, "REQUIRE(" #cond ")");           \
            return;                                                             \
        }                                                                       \
    } while (0)

#define AFF_TEST_MAIN() \
    int main(int argc, char** argv) { return aff_test::run_all(argc, argv); }
