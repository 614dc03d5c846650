// A deliberately faulty program for test_sanitizers.py: in a sanitizer build, each mode commits one fault
// that AddressSanitizer, LeakSanitizer or UBSan must report, under the options cmake/sanitizers.cmake
// gives every test, with a failing exit code. "clean" commits none and must exit 0. Built only in
// sanitizer builds (tests/native/register_sanitizers.cmake); never linked into anything else.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace {

// volatile: the optimiser may not see through the values and drop the fault.
volatile int g_index = 4;
volatile int g_big = std::numeric_limits<int>::max();
void* volatile g_sink = nullptr;

int heap_overflow() {
    int* a = new int[4];
    a[g_index] = 1;  // one past the end
    int r = a[0];
    delete[] a;
    return r;
}

int leak() {
    g_sink = std::malloc(1234);  // the only pointer to it is overwritten: unreachable at exit
    g_sink = nullptr;
    return 0;
}

volatile int g_result = 0;

void signed_overflow() {
    int x = g_big;
    g_result = x + 1;  // UB: signed overflow (stored, so the compiler cannot fold the sum away)
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: sanitizer_probe clean|heap-overflow|leak|signed-overflow\n");
        return 2;
    }
    const char* m = argv[1];
    if (std::strcmp(m, "clean") == 0) return 0;
    if (std::strcmp(m, "heap-overflow") == 0) {
        heap_overflow();
        return 0;  // reached only when ASan did not halt
    }
    if (std::strcmp(m, "leak") == 0) return leak();
    if (std::strcmp(m, "signed-overflow") == 0) {
        signed_overflow();
        return 0;  // reached only when UBSan did not halt
    }
    std::fprintf(stderr, "sanitizer_probe: unknown mode '%s'\n", m);
    return 2;
}
