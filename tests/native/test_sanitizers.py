"""The sanitizer set-up: tools/sanitizers/ and cmake/sanitizers.cmake (CONTRIBUTING.md "Sanitizers").

usage: test_sanitizers.py SOURCE_DIR BUILD_DIR [SANITIZER_PROBE]

Every build: the suppression files are well formed, every rule has its reason in the comment line(s)
right above it, and no rule can match code of ours: its pattern, with the runtime's matching rules
(a substring match; '*' matches any run of characters, '^' / '$' anchor at the start / end), must match
none of our source paths, none of our binaries' file names, and none of the functions our binaries
define in namespace aff (read with `nm -C` from the build's bin/ and python/ folders).

With SANITIZER_PROBE (sanitizer builds, run by ctest, which sets the options): the options are there;
this python (Debian's, not instrumented) carries the ASan runtime and the processes it starts do not
inherit LD_PRELOAD; and the probe's planted heap overflow, leak and signed overflow each end with a
report and a non-zero exit, while its clean run exits 0 with nothing on stderr."""
import os
import re
import subprocess
import sys

from testlib import case, finish

SRC = os.path.abspath(sys.argv[1])
BUILD = os.path.abspath(sys.argv[2])
PROBE = sys.argv[3] if len(sys.argv) > 3 else None
SAN = os.path.join(SRC, "tools", "sanitizers")

# Check types each runtime knows (gcc 12 libsanitizer): LSan has one, UBSan names its checks.
LSAN_TYPES = {"leak"}
UBSAN_TYPES = {"undefined", "null", "alignment", "object-size", "signed-integer-overflow", "shift-base",
               "shift-exponent", "integer-divide-by-zero", "unreachable", "return", "vla-bound",
               "float-divide-by-zero", "float-cast-overflow", "bool", "enum", "vptr", "nonnull-attribute",
               "returns-nonnull-attribute", "bounds", "pointer-overflow", "builtin", "function",
               "invalid-builtin-use", "implicit-conversion", "nullability-arg", "nullability-assign",
               "nullability-return", "unsigned-integer-overflow"}


def template_match(pattern, text):
    """The runtime's suppression matching, written from its documented behaviour: '^' anchors at the
    start, '$' at the end, '*' matches any run, the rest is a substring match."""
    start = pattern.startswith("^")
    end = pattern.endswith("$")
    core = pattern[1 if start else 0: len(pattern) - (1 if end else 0)]
    rx = ".*".join(re.escape(part) for part in core.split("*"))
    rx = ("^" if start else "") + rx + ("$" if end else "")
    return re.search(rx, text) is not None


def read_rules(path, types):
    """[(line number, type, pattern, reason)]; asserts the format."""
    rules = []
    comment = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            s = line.strip()
            if s.startswith("#"):
                comment.append(s.lstrip("#").strip())
                continue
            if not s:
                comment = []
                continue
            assert ":" in s, f"{path}:{n}: '{s}' is not 'type:pattern'"
            t, pat = s.split(":", 1)
            assert t in types, f"{path}:{n}: '{t}' is not a suppression type of this runtime ({sorted(types)})"
            assert pat.strip() == pat and pat, f"{path}:{n}: empty or padded pattern '{pat}'"
            reason = " ".join(c for c in comment if c)
            assert len(reason) >= 20, f"{path}:{n}: rule '{s}' has no reason in the comment line(s) above it"
            rules.append((n, t, pat, reason))
    return rules


def our_names():
    """Strings a rule must not match: our source paths (absolute and relative), our binaries' names, and the
    aff:: functions they define."""
    names = set()
    for top in ("engine", "native", "shared", "web", "tests", "tools", "bench"):
        for d, _, files in os.walk(os.path.join(SRC, top)):
            for fn in files:
                p = os.path.join(d, fn)
                names.add(p)
                names.add(os.path.relpath(p, SRC))
    binaries = []
    for sub in ("bin", "python"):
        d = os.path.join(BUILD, sub)
        if os.path.isdir(d):
            for fn in sorted(os.listdir(d)):
                p = os.path.join(d, fn)
                with open(p, "rb") as f:
                    if f.read(4) == b"\x7fELF":
                        binaries.append(p)
                        names.add(p)
    functions = set()
    for b in binaries:
        out = subprocess.run(["nm", "-C", "--defined-only", b], capture_output=True, text=True).stdout
        for line in out.splitlines():
            parts = line.split(" ", 2)
            if len(parts) == 3 and parts[1] in "TtWw" and "aff::" in parts[2]:
                functions.add(parts[2])
    return names, binaries, functions


NAMES, BINARIES, FUNCTIONS = our_names()
RULES = {}


@case
def rules_are_well_formed_with_reasons():
    RULES["lsan.supp"] = read_rules(os.path.join(SAN, "lsan.supp"), LSAN_TYPES)
    RULES["ubsan.supp"] = read_rules(os.path.join(SAN, "ubsan.supp"), UBSAN_TYPES)


@case
def we_see_our_code():
    # The check below is only as good as this list: the binaries built so far and their aff:: functions.
    assert BINARIES, f"no binary in {BUILD}/bin"
    assert len(FUNCTIONS) > 50, f"only {len(FUNCTIONS)} aff:: functions read from {BINARIES}"
    assert any(f.startswith("aff::rle_encode(") for f in FUNCTIONS), "aff::rle_encode not among our functions"


@case
def matching_rules_follow_the_runtime():
    assert template_match("libonnxruntime.so", "/x/lib/libonnxruntime.so.1.29.0")
    assert template_match("^ImGui::*Render", "ImGui::Foo::Render(int)")
    assert not template_match("^ImGui::", "aff::draw(ImGui::IO&)")
    assert template_match("ImGui", "aff::draw(ImGui::IO&)")
    assert template_match("_loader.h$", "/a/imgui_impl_opengl3_loader.h")
    assert not template_match("_loader.h$", "/a/imgui_impl_opengl3_loader.hpp")


@case
def suppressions_name_no_code_of_ours():
    assert RULES, "the suppression files could not be read (see above)"
    bad = []
    for fn, rules in RULES.items():
        for n, t, pat, _ in rules:
            hits = [x for x in NAMES | FUNCTIONS if template_match(pat, x)]
            if hits:
                bad.append(f"{fn}:{n} '{t}:{pat}' matches ours, e.g. {sorted(hits)[:3]}")
    assert not bad, "a suppression may name third-party code only:\n  " + "\n  ".join(bad)


if PROBE:
    @case
    def options_reach_the_test():
        asan = os.environ.get("ASAN_OPTIONS", "")
        lsan = os.environ.get("LSAN_OPTIONS", "")
        ubsan = os.environ.get("UBSAN_OPTIONS", "")
        for opt in ("halt_on_error=1", "detect_leaks=1"):
            assert opt in asan.split(":"), f"ASAN_OPTIONS '{asan}' lacks {opt}"
        assert f"suppressions={SAN}/lsan.supp" in lsan.split(":"), f"LSAN_OPTIONS '{lsan}'"
        for opt in (f"suppressions={SAN}/ubsan.supp", "halt_on_error=1", "print_stacktrace=1"):
            assert opt in ubsan.split(":"), f"UBSAN_OPTIONS '{ubsan}' lacks {opt}"

    @case
    def python_carries_the_runtime_and_its_children_do_not():
        runtime = os.environ.get("AFF_ASAN_RUNTIME", "")
        assert os.path.exists(runtime), f"AFF_ASAN_RUNTIME '{runtime}' is not a file"
        real = os.path.realpath(runtime)
        with open("/proc/self/maps") as f:
            maps = f.read()
        assert real in maps, f"{real} is not mapped into this python ({sys.executable})"
        assert "LD_PRELOAD" not in os.environ, f"LD_PRELOAD={os.environ.get('LD_PRELOAD')} left for children"
        p = subprocess.run(["sh", "-c", 'echo "[$LD_PRELOAD]"; grep -c libasan /proc/$$/maps || true'],
                           capture_output=True, text=True)
        assert p.stdout.split() == ["[]", "0"], f"a shell started by python got: {p.stdout!r}"
        code = "import sys; print(open('/proc/self/maps').read().count('libasan') > 0)"
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        assert p.returncode == 0 and p.stdout.strip() == "True", f"a child python: {p.stdout!r} {p.stderr!r}"

    def probe(mode):
        return subprocess.run([PROBE, mode], capture_output=True, text=True, timeout=60)

    @case
    def clean_run_is_clean():
        p = probe("clean")
        assert p.returncode == 0 and p.stderr == "", f"exit {p.returncode}, stderr: {p.stderr}"

    @case
    def heap_overflow_fails():
        p = probe("heap-overflow")
        assert p.returncode != 0, f"exit 0 after a heap overflow; stderr: {p.stderr}"
        # Either runtime may see it first: ASan's shadow memory, or UBSan's object-size check (gcc knows
        # the array's size at -O1); both report the line.
        assert ("ERROR: AddressSanitizer: heap-buffer-overflow" in p.stderr
                or "with insufficient space for an object of type 'int'" in p.stderr), p.stderr
        assert "sanitizer_probe.cpp:" in p.stderr, f"no source line in the report: {p.stderr}"

    @case
    def leak_fails():
        p = probe("leak")
        assert p.returncode != 0, f"exit 0 after a leak; stderr: {p.stderr}"
        assert "ERROR: LeakSanitizer: detected memory leaks" in p.stderr, p.stderr
        assert "1234 byte(s) leaked" in p.stderr, p.stderr

    @case
    def signed_overflow_fails():
        p = probe("signed-overflow")
        assert p.returncode != 0, f"exit 0 after a signed overflow (UBSan did not halt); stderr: {p.stderr}"
        assert "signed integer overflow" in p.stderr, p.stderr
        assert "sanitizer_probe.cpp" in p.stderr, p.stderr

finish()
