"""The repository stands alone: no tracked file sends its reader outside the repository for a fact, and
every citation of docs/reference/ names a page and a section that exist there.

usage: test_selfcontained.py SOURCE_DIR      (any python3; no third-party modules)

What counts as a reference outside: a relative path that climbs into a sibling `shared` folder (two
dots, a slash, then `shared`), an absolute path into the team's `/work` `shared` folder, or one of the
handbook's folders and pages (`reference/`, `seeds/`, `data/`, `hooks/`, `style.md`) under a `shared/`
path that this repository does not have. Facts go into docs/reference/ instead (docs/reference/README.md).

Citations checked (docs/reference/README.md describes the forms):
  docs/reference/X.md                    the page exists;
  docs/reference/X.md section N          ... and has a heading numbered N ("sections 4-6", "3 and 4" too);
  docs/reference/X.md "Heading"          ... and contains that text (the heading or the named item);
  X.md section N / X.md "Heading"        the same, when X.md is a page of docs/reference/.

The files are the tracked ones plus untracked, not ignored ones (`git ls-files`) when git is there and the
source is a work tree; otherwise the tree is walked, leaving out .git, node_modules, __pycache__ and CMake
build folders. Binary files (a NUL byte) are skipped, and so is this file, whose planted faults are its
test data. Before the repository, the checker is run on a
small tree written here with planted faults, so a checker that finds nothing cannot pass."""
import os
import re
import subprocess
import sys
import tempfile

from testlib import case, finish

if len(sys.argv) != 2:
    sys.exit(__doc__)
SOURCE = os.path.abspath(sys.argv[1])
SELF = os.path.realpath(__file__)

# The patterns are written so that this file does not match them itself.
OUTSIDE = [
    (re.compile(r"\.\./+shared\b"), "a relative path into a shared folder outside the repository"),
    (re.compile(r"/work/+shared\b"), "an absolute path into the team's shared folder"),
]
HANDBOOK = re.compile(r"(?<![\w.-])shared/+(reference/|seeds\b|data/|hooks/|style\.md)")
CITE_PATH = re.compile(r"docs/reference/([A-Za-z0-9_.-]+\.md)")
CITE_BARE = re.compile(r"(?<![\w./-])([A-Za-z0-9_-]+\.md)")
# What follows a cited page: optional ", " or " ", then `section(s) N[-M| and M|, M...]` or `"Heading"`.
SECTIONS = re.compile(r"^,?\s*sections?\s+(\d+(?:\s*(?:-|and|,)\s*\d+)*)")
HEADING = re.compile(r'^,?\s*"([^"]+)"')
SKIP_DIRS = {".git", "node_modules", "__pycache__"}


def list_files(root, use_git=True):
    """Repository-relative paths of the files to check."""
    if use_git:
        try:
            p = subprocess.run(["git", "-C", root, "ls-files", "-z", "--cached", "--others",
                                "--exclude-standard"], capture_output=True)
            if p.returncode == 0:
                names = [n for n in p.stdout.decode("utf-8", "surrogateescape").split("\0") if n]
                return sorted(n for n in names if os.path.isfile(os.path.join(root, n)))
        except OSError:  # no git on this machine
            pass
    out = []
    for d, dirs, files in os.walk(root):
        dirs[:] = sorted(x for x in dirs if x not in SKIP_DIRS and not (d == root and x.startswith("build"))
                         and not os.path.exists(os.path.join(d, x, "CMakeCache.txt")))
        for f in sorted(files):
            if f.endswith(".pyc"):
                continue
            out.append(os.path.relpath(os.path.join(d, f), root))
    return out


def section_numbers(text):
    """The numbers of the page's numbered headings ("## 4. The reward" -> 4)."""
    return {int(m.group(1)) for m in re.finditer(r"(?m)^#{1,6}\s*(?:section\s+)?(\d+)(?:[.):]|\s)", text)}


def cited_numbers(spec):
    """"4-6" -> 4, 5, 6; "3 and 4" -> 3, 4; "1, 2" -> 1, 2."""
    nums = []
    for part in re.split(r"\s*(?:and|,)\s*", spec):
        if "-" in part:
            a, b = (int(x) for x in part.split("-"))
            nums.extend(range(a, b + 1))
        elif part.strip():
            nums.append(int(part))
    return nums


def norm(s):
    return " ".join(s.lower().split())


def check_tree(root, use_git=True):
    """Problems as 'path:line: what', in file and line order."""
    ref_dir = os.path.join(root, "docs", "reference")
    pages = {}
    problems = []

    def page(name):
        if name not in pages:
            path = os.path.join(ref_dir, name)
            pages[name] = open(path, encoding="utf-8").read() if os.path.isfile(path) else None
        return pages[name]

    def check_citation(where, name, rest, must_exist):
        text = page(name)
        if text is None:
            if must_exist:
                problems.append(f"{where}: cites docs/reference/{name}, which does not exist")
            return
        m = SECTIONS.match(rest)
        if m:
            have = section_numbers(text)
            for n in cited_numbers(m.group(1)):
                if n not in have:
                    problems.append(f"{where}: cites {name} section {n}, "
                                    f"but the page has no heading numbered {n}")
        m = HEADING.match(rest)
        if m and norm(m.group(1)) not in norm(text):
            problems.append(f'{where}: cites {name} "{m.group(1)}", which the page does not contain')

    for rel in list_files(root, use_git):
        if os.path.realpath(os.path.join(root, rel)) == SELF:  # the checker plants faults in its own text
            continue
        try:
            data = open(os.path.join(root, rel), "rb").read()
        except OSError as e:
            problems.append(f"{rel}: cannot read: {e}")
            continue
        if b"\0" in data[:8192]:
            continue
        for no, line in enumerate(data.decode("utf-8", "replace").splitlines(), 1):
            where = f"{rel}:{no}"
            outside = [what for rx, what in OUTSIDE if rx.search(line)]
            for what in outside:
                problems.append(f"{where}: {what}: {line.strip()[:100]}")
            m = HANDBOOK.search(line)
            if m and not outside and not os.path.exists(os.path.join(root, "shared", m.group(1).rstrip("/"))):
                problems.append(f"{where}: the handbook's shared/{m.group(1)} is not part of the repository: "
                                f"{line.strip()[:100]}")
            for m in CITE_PATH.finditer(line):
                check_citation(where, m.group(1), line[m.end():], True)
            for m in CITE_BARE.finditer(line):
                if m.group(1) != "README.md" and page(m.group(1)) is not None:
                    check_citation(where, m.group(1), line[m.end():], False)
    return problems


def write(root, rel, text):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def planted_tree(root):
    """A small tree with known faults; the expected findings are listed by hand in the test below."""
    up = ".." + "/"  # kept apart so that this file never contains the pattern it looks for
    write(root, "docs/reference/facts.md", "# Facts\n\n## 1. One\ntext\n\n## 2. Two\n### Worked example\n")
    write(root, "docs/reference/README.md", "# Index\n")
    write(root, "engine/a.h",
          "// ref: docs/reference/facts.md section 2\n"                # fine
          "// ref: " + up + "shared/reference/facts.md section 1\n"   # line 2: outside
          "// ref: docs/reference/facts.md sections 1-3\n")           # line 3: no section 3
    write(root, "native/b.cpp",
          "x = 1;  // facts.md section 7 and facts.md \"Worked example\"\n"  # line 1: no section 7
          "# see /work/" + "shared/seeds/paper.txt\n"                      # line 2: outside
          "// docs/reference/gone.md \"Anything\"\n"                        # line 3: no such page
          "// facts.md \"Missing heading\"; formats.md section 9\n")       # line 4: no such text
    write(root, "README.md",
          "[paper](" + up + up + "shared/seeds)\n"                # line 1: outside
          "shared/studio is ours; shared/style" + ".md\n")        # line 2: the handbook's page
    write(root, "assets/blob.bin", "\0" + up + "shared/x")        # binary: skipped
    write(root, "build/copy.md", up + "shared/reference/facts.md\n")  # build folder: skipped
    write(root, "out/CMakeCache.txt", "")
    write(root, "out/gen.h", "// " + up + "shared/data/x\n")      # a CMake build folder: skipped


@case
def planted_faults_are_found():
    with tempfile.TemporaryDirectory() as root:
        planted_tree(root)
        got = check_tree(root, use_git=False)
        locations = sorted(p.split(": ")[0] for p in got)
        want = sorted(["README.md:1", "README.md:2", "engine/a.h:2", "engine/a.h:3", "native/b.cpp:1",
                       "native/b.cpp:2", "native/b.cpp:3", "native/b.cpp:4"])
        assert locations == want, "found:\n  " + "\n  ".join(got)
        text = "\n".join(got)
        assert "facts.md section 3, but the page has no heading numbered 3" in text, text
        assert "facts.md section 7" in text and "gone.md, which does not exist" in text, text
        assert '"Missing heading", which the page does not contain' in text, text
        assert "section 1-3" not in text and "facts.md section 2," not in text, text


@case
def planted_shared_studio_path_is_allowed():
    # A shared/ folder of the repository's own (the studio) is not the handbook: shared/studio/host.h is fine,
    # and shared/data/ is fine too once the repository has such a folder.
    with tempfile.TemporaryDirectory() as root:
        write(root, "docs/reference/README.md", "# Index\n")
        write(root, "shared/data/x.txt", "")
        write(root, "a.cpp", "// shared/studio/host.h, shared/data/x.txt\n// shared/reference/y.md\n")
        got = check_tree(root, use_git=False)
        assert [p.split(": ")[0] for p in got] == ["a.cpp:2"], got


@case
def repository_has_no_outside_references():
    got = check_tree(SOURCE)
    assert not got, f"{len(got)} problem(s): put the fact in docs/reference/ (our words, sources named) " \
        f"and cite a page and section that exist there (docs/reference/README.md):\n  " + "\n  ".join(got)


@case
def repository_walk_agrees_without_git():
    # The same check when git is absent (a tarball): walking the tree finds nothing either.
    got = check_tree(SOURCE, use_git=False)
    assert not got, f"{len(got)} problem(s):\n  " + "\n  ".join(got)


@case
def repository_files_are_listed():
    # Guards against a listing that silently finds no files: the tree's own key files are in it.
    files = set(list_files(SOURCE))
    for f in ["README.md", "docs/reference/README.md", "docs/reference/affordance-r1.md",
              "engine/include/aff/rle.h"]:
        assert f in files, f"{f} not listed ({len(files)} files)"


finish()
