"""word2vec readers and similarity against the real gensim (Debian's python3-gensim).

gensim itself writes a small random vector file in both formats (KeyedVectors.save_word2vec_format,
binary=True and False) and loads them back (load_word2vec_format); vectors_probe (the engine's
word_vectors_load_file + word_vectors::similarity) loads the same files. Checks: every similarity
within 2e-6 of gensim's KeyedVectors.similarity, the same words out of vocabulary, bit-identical
vectors from both formats and from gensim, keep and limit, and errors on damaged files.

usage: test_vectors.py PATH/TO/vectors_probe   (run with Debian's /usr/bin/python3)"""
import os
import shutil
import subprocess
import sys
import tempfile

try:
    import numpy as np
    from gensim.models import KeyedVectors
except ImportError as e:  # a missing dependency is a failure, never a skip
    print(f"FAIL: {e}: this test needs Debian's python3-gensim (and python3-numpy): run tools/setup.sh")
    sys.exit(1)

PROBE = sys.argv[1]
TOL = 2e-6
results = {"passed": 0, "failed": 0}


def case(fn):
    try:
        fn()
        results["passed"] += 1
        print(f"ok   {fn.__name__}")
    except Exception as e:  # an assertion, or a crash of the case itself
        results["failed"] += 1
        print(f"FAIL {fn.__name__}: {type(e).__name__}: {e}")
    return fn


def probe(path, pairs=(), args=(), check=0):
    stdin = "".join(f"{a}\t{b}\n" for a, b in pairs)
    p = subprocess.run([PROBE, *args, path], input=stdin.encode("utf-8"), capture_output=True)
    assert p.returncode == check, f"vectors_probe exit {p.returncode} (wanted {check}) on {path} {args}\n" \
                                  f"stderr: {p.stderr.decode('utf-8', 'replace')}"
    return p.stdout.decode("utf-8"), p.stderr.decode("utf-8", "replace")


def parse_pairs(out):
    res = {}
    for line in out.splitlines():
        if line.startswith("loaded "):
            continue
        parts = line.split("\t")
        if len(parts) == 3:
            res[(parts[0], parts[1])] = None if parts[2] == "oov" else float(parts[2])
    return res


def parse_dump(out):
    lines = out.splitlines()
    head = lines[0].split()
    assert head[0] == "loaded", lines[0]
    rows = {}
    order = []
    for line in lines[1:]:
        if "\t" not in line:
            continue
        parts = line.split("\t")
        if len(parts) != 2:  # a similarity line "a\tb\tvalue"
            continue
        w, hexes = parts
        bits = np.array([int(h, 16) for h in hexes.split()], dtype=np.uint32)
        rows[w] = bits.view(np.float32)
        order.append(w)
    return int(head[1]), int(head[2]), int(head[3]), rows, order


# ---------------------------------------------------------------------------------------------
# The data: 300 random words of dimension 50 plus the words the reward cares about.

rng = np.random.default_rng(20240601)
DIM = 50
special = ["hold", "Hold", "HOLD", "grasp", "cut_with", "cut", "sit_on", "pour",
           "über", "naïve", "杯子", "чашка", "emoji_\U0001F600", "x"]
words = special + [f"w{i}_{''.join(rng.choice(list('abcdefghij'), 5))}" for i in range(300)]
vectors = rng.normal(0.0, 0.15, size=(len(words), DIM)).astype(np.float32)
vectors[words.index("x")] = 0.0                                  # the zero vector
vectors[words.index("HOLD")] = vectors[words.index("hold")] * np.float32(3.0)  # parallel to hold
vectors[words.index("pour")] = -vectors[words.index("grasp")]   # opposite

tmp = tempfile.mkdtemp(prefix="aff_vectors_")
BIN = os.path.join(tmp, "vectors.bin")
TXT = os.path.join(tmp, "vectors.txt")
kv_src = KeyedVectors(DIM)
kv_src.add_vectors(words, vectors)
kv_src.save_word2vec_format(BIN, binary=True)
kv_src.save_word2vec_format(TXT, binary=False)
kv_bin = KeyedVectors.load_word2vec_format(BIN, binary=True)
kv_txt = KeyedVectors.load_word2vec_format(TXT, binary=False)

pairs = [(a, b) for a in special for b in special]
for i in range(400):
    pairs.append((words[rng.integers(len(words))], words[rng.integers(len(words))]))
oov_pairs = [("hold", "holding"), ("Grasp", "hold"), ("", "hold"), ("hold", "cut with"), ("nope", "nada")]


@case
def similarities_match_gensim():
    for path, kv in ((BIN, kv_bin), (TXT, kv_txt)):
        got = parse_pairs(probe(path, pairs)[0])
        assert len(got) == len(set(pairs)), f"{len(got)} answers for {len(set(pairs))} pairs"
        worst, exact = 0.0, 0
        for (a, b) in set(pairs):
            want = float(kv.similarity(a, b))
            g = got[(a, b)]
            assert g is not None, f"{a!r} {b!r}: probe says oov"
            d = abs(g - want)
            worst = max(worst, d)
            exact += d == 0
            assert d <= TOL, f"{os.path.basename(path)}: similarity({a!r}, {b!r}) = {g!r}, gensim {want!r}"
        print(f"     {os.path.basename(path)}: {len(set(pairs))} pairs, max |diff| {worst:.3g}, "
              f"bit-identical {exact}")


@case
def special_values():
    got = parse_pairs(probe(BIN, [("x", "hold"), ("hold", "HOLD"), ("grasp", "pour")])[0])
    assert got[("x", "hold")] == 0.0 == float(kv_bin.similarity("x", "hold")), got
    assert abs(got[("hold", "HOLD")] - 1.0) <= TOL, got        # parallel vectors
    assert abs(got[("grasp", "pour")] + 1.0) <= TOL, got       # opposite vectors


@case
def out_of_vocabulary():
    for path in (BIN, TXT):
        got = parse_pairs(probe(path, oov_pairs)[0])
        for (a, b) in oov_pairs:
            assert got[(a, b)] is None, f"{(a, b)} should be oov, got {got[(a, b)]}"
            known = a in kv_bin.key_to_index and b in kv_bin.key_to_index
            assert not known, f"{(a, b)} is known to gensim"
        # Capitalised words are different words, as in gensim ("Hold" is in the file here).
        got = parse_pairs(probe(path, [("Hold", "hold")])[0])
        assert got[("Hold", "hold")] is not None


@case
def both_formats_give_gensims_vectors():
    n_b, dim_b, count_b, rows_b, order_b = parse_dump(probe(BIN, args=["--dump"])[0])
    n_t, dim_t, count_t, rows_t, order_t = parse_dump(probe(TXT, args=["--dump"])[0])
    assert (n_b, dim_b, count_b) == (len(words), DIM, len(words)), (n_b, dim_b, count_b)
    assert (n_t, dim_t, count_t) == (len(words), DIM, len(words)), (n_t, dim_t, count_t)
    assert order_b == list(kv_bin.index_to_key) == order_t, "row order differs from the file's"
    for w in words:
        vb, vt = rows_b[w], rows_t[w]
        assert vb.tobytes() == vt.tobytes(), f"{w!r}: binary and text vectors differ"
        assert vb.tobytes() == kv_bin[w].tobytes(), f"{w!r}: differs from gensim's binary load"
        assert vt.tobytes() == kv_txt[w].tobytes(), f"{w!r}: differs from gensim's text load"


@case
def format_override():
    # Text read as binary is garbage or an error, never the right vectors.
    p = subprocess.run([PROBE, "--format", "binary", "--dump", TXT], capture_output=True)
    if p.returncode == 0:
        _, _, _, rows, _ = parse_dump(p.stdout.decode("utf-8", "replace"))
        assert rows.get("hold") is None or rows["hold"].tobytes() != kv_txt["hold"].tobytes()
    # Forcing the right format works.
    _, _, _, rows, _ = parse_dump(probe(TXT, args=["--format", "text", "--dump"])[0])
    assert rows["über"].tobytes() == kv_txt["über"].tobytes()
    _, _, _, rows, _ = parse_dump(probe(BIN, args=["--format", "binary", "--dump"])[0])
    assert rows["杯子"].tobytes() == kv_bin["杯子"].tobytes()


@case
def keep_and_limit():
    keep = ["hold", "杯子", "cut_with", "absent_word"]
    out, _ = probe(BIN, [("hold", "杯子"), ("hold", "grasp")], args=["--keep", ",".join(keep), "--dump"])
    n, dim, count, rows, _ = parse_dump(out)
    assert (n, count) == (3, len(words)), (n, count)
    assert sorted(rows) == sorted(["hold", "杯子", "cut_with"]), sorted(rows)
    got = parse_pairs(out)
    assert abs(got[("hold", "杯子")] - float(kv_bin.similarity("hold", "杯子"))) <= TOL
    assert got[("hold", "grasp")] is None  # not kept
    for path, binary in ((BIN, True), (TXT, False)):
        kv5 = KeyedVectors.load_word2vec_format(path, binary=binary, limit=5)
        n, _, _, rows, order = parse_dump(probe(path, args=["--limit", "5", "--dump"])[0])
        assert order == list(kv5.index_to_key), (order, kv5.index_to_key)
        for w in order:
            assert rows[w].tobytes() == kv5[w].tobytes()


def gensim_fails(path, binary):
    try:
        KeyedVectors.load_word2vec_format(path, binary=binary)
        return False
    except Exception:
        return True


@case
def damaged_files():
    raw = open(BIN, "rb").read()
    bad = os.path.join(tmp, "truncated.bin")
    with open(bad, "wb") as f:
        f.write(raw[: len(raw) - 10])
    assert gensim_fails(bad, True), "gensim loads the truncated file"
    _, err = probe(bad, check=1)
    assert bad in err, err
    assert f"entry {len(words)} of {len(words)}" in err, err
    assert "truncated" in err, err

    lines = open(TXT, "rb").read().split(b"\n")
    lines[3] = b" ".join(lines[3].split(b" ")[:-1])  # entry 3 (line 4) loses a value
    badt = os.path.join(tmp, "short_line.txt")
    open(badt, "wb").write(b"\n".join(lines))
    assert gensim_fails(badt, False), "gensim loads the damaged text file"
    _, err = probe(badt, check=1)
    assert f"{badt}:4:" in err, err
    assert "entry 3 of" in err and f"{DIM - 1} values" in err, err

    hdr = os.path.join(tmp, "bad_header.bin")
    open(hdr, "wb").write(b"three 50\n" + raw.split(b"\n", 1)[1])
    assert gensim_fails(hdr, True)
    _, err = probe(hdr, check=1)
    assert hdr in err and "header" in err, err

    _, err = probe(os.path.join(tmp, "missing.bin"), check=1)
    assert "missing.bin" in err and "cannot open" in err, err


shutil.rmtree(tmp, ignore_errors=True)

print(f"{results['passed']} passed, {results['failed']} failed")
sys.exit(0 if results["failed"] == 0 and results["passed"] > 0 else 1)
