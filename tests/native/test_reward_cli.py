"""Integration tests of `affordance reward`: a JSONL of real and constructed responses through the real
binary, for each profile. Expected terms are hand-computed from docs/reference/affordance-r1.md
sections 4-6 and docs/reward.md (the same cases as tests/engine/test_reward.cpp, where the arithmetic
is written out); GRPO advantages are recomputed here with numpy.

usage: test_reward_cli.py BUILD_BIN_DIR   (run with Debian's /usr/bin/python3 + python3-numpy)

The case builder (build_cases, run_reward) is shared with test_python_module.py."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURES = os.path.join(HERE, "..", "fixtures", "affordance-r1-outputs")
TERMS = ("think_format", "answer_format", "accuracy", "non_repeat", "affordance", "box_num")
REWARD_KEYS = set(TERMS) | {"total"}
PROFILES = ("reference", "default", "vision-reasoner")


# ---- building responses ---------------------------------------------------------------------------

def pred(box, pt, aff="hold"):
    return {"bbox_2d": list(box), "point_2d": list(pt), "affordance": aff}


def gt(box, pt):
    return {"bbox_2d": list(box), "point_2d": list(pt)}


def js(v):
    return json.dumps(v)  # "[{"bbox_2d": [105, 105, 205, 205], ...}]": no '.' anywhere


HEAD = "<think>The knife has a handle and a blade</think>\n<rethink>The handle is the part to hold</rethink>\n<answer>"


def r1(answer_text):
    return HEAD + answer_text + "</answer>"


def vr(answer_text):
    return "<think>The knife has a handle</think>\n<answer>" + answer_text + "</answer>"


# Real outputs: (file, box, point, affordance, reference think of the extracted response, default think).
# chair and hammer close all three tags; knife2, knife3, mug miss </think>, mug1 misses </rethink>.
REAL = [
    ("chair.txt", [330, 319, 760, 510], [480, 400], "sit", 1, 1),
    ("hammer.txt", [0, 274, 522, 786], [25, 746], "hold", 1, 1),
    ("knife2.txt", [415, 3, 755, 306], [664, 66], "hold", 0, 0),
    ("knife3.txt", [620, 19, 776, 199], [731, 70], "hold", 0, 0),
    ("mug.txt", [570, 182, 810, 630], [752, 314], "grasp", 0, 0),
    ("mug1.txt", [482, 266, 701, 546], [656, 404], "grasp", 0, 0),
]


def extract_response(text):
    """Drops the question line (the first line, or the last when the text opens with <think>) and trims."""
    if text.lstrip().startswith("<think>"):
        r = text[: text.rindex("\n")]
    else:
        r = text[text.index("\n") + 1:]
    return r.strip(" \n\t\r")


def accumulate(item_scores):
    """aff_r1.py's answer_format: += item / count, item by item (Python float arithmetic)."""
    s = 0.0
    for v in item_scores:
        s += v / len(item_scores)
    return s


def build_cases():
    """Returns (lines, expect): lines are dicts for the JSONL; expect[i] maps a profile to the hand
    expected six terms (None: not checked). 'default' expectations assume exact match (--no-wordnet)."""
    W_PRED = pred([105, 105, 205, 205], [160, 160])
    W_GT = gt([100, 100, 200, 200], [150, 150])
    FAR_GT = gt([600, 600, 700, 700], [650, 650])
    sol1 = js([W_GT])
    lines, expect = [], []

    def add(name, response, solution, aff, ref, dflt, vrp, **extra):
        line = {"id": name, "response": response, "solution": solution, "aff_name": aff}
        line.update(extra)
        lines.append(line)
        expect.append({"reference": ref, "default": dflt, "vision-reasoner": vrp})

    for f, box, pt, aff, t_ref, t_def in REAL:
        with open(os.path.join(FIXTURES, f), encoding="utf-8") as fh:
            raw = fh.read()
        sol = js([gt(box, pt)])
        # extracted: answer 3, accuracy 3 (own box/point), non_repeat 1 (no repeated sentence in any
        # file), affordance 1 (exact, own word), box_num 1; vision-reasoner: rethink breaks its fullmatch.
        add("real-" + f, extract_response(raw), sol, aff, (t_ref, 3, 3, 1, 1, 1), (t_def, 3, 3, 1, 1, 1),
            (0, 2, 3, 1, 0, 0), meta={"file": f, "kind": "extracted"})
        # raw file, question before or after: think 0 in every profile.
        add("raw-" + f, raw, sol, aff, (0, 3, 3, 1, 1, 1), (0, 3, 3, 1, 1, 1), (0, 2, 3, 1, 0, 0),
            meta={"file": f, "kind": "raw"})

    ok = r1(js([W_PRED]))
    add("worked", ok, sol1, "hold", (1, 3, 3, 1, 1, 1), (1, 3, 3, 1, 1, 1), (0, 2, 3, 1, 0, 0))
    add("worked-two-gt", ok, js([W_GT, FAR_GT]), "hold", (1, 3, 1.5, 1, 1, 0), (1, 3, 1.5, 1, 1, 0), (0, 2, 1.5, 1, 0, 0))
    add("worked-solution-as-list", ok, [W_GT], "hold", (1, 3, 3, 1, 1, 1), (1, 3, 3, 1, 1, 1), (0, 2, 3, 1, 0, 0))
    add("unparseable", "I think the handle", sol1, "hold", (0, 0, 0, 1, 0, 0), (0, 0, 0, 0, 0, 0), (0, 0, 0, 1, 0, 0))
    add("broken-json", r1('[{"bbox_2d": [105,105,205,205]'), sol1, "hold", (1, 0, 0, 1, 0, 0), (0, 0, 0, 0, 0, 0),
        (0, 0, 0, 1, 0, 0))
    add("trailing-space", ok + " ", sol1, "hold", (0, 3, 3, 1, 1, 1), (1, 3, 3, 1, 1, 1), (0, 2, 3, 1, 0, 0))
    add("two-answers", ok + "<answer>" + js([FAR_GT, FAR_GT]) + "</answer>", sol1, "hold", (1, 3, 3, 1, 1, 1),
        (0, 3, 3, 1, 1, 1), (0, 2, 3, 1, 0, 0))
    add("object-answer", r1('{"affordance": "hold"}'), sol1, "hold", (1, 1, 0, 1, 0, 1), (0, 0, 0, 0, 0, 0),
        (0, 0, 0, 1, 0, 0))
    add("string-answer", r1('"ab"'), js([W_GT, FAR_GT]), "hold", (1, 0, 0, 1, 0, 1), (0, 0, 0, 0, 0, 0), (0, 0, 0, 1, 0, 0))
    add("empty-list", r1("[]"), sol1, "hold", (1, 0, 0, 1, 0, 0), (1, 0, 0, 1, 0, 0), (0, 0, 0, 1, 0, 0))
    A, B = gt([100, 100, 199, 199], [150, 150]), gt([300, 300, 399, 399], [350, 350])
    two = js([pred(A["bbox_2d"], A["point_2d"]), pred(B["bbox_2d"], B["point_2d"])])
    add("two-items-hold", r1(two), js([A, B]), "hold", (1, 3, 3, 1, 0, 1), (1, 3, 3, 1, 1, 1), (0, 2, 3, 1, 0, 0))
    bad = js([pred(A["bbox_2d"], A["point_2d"]), {"bbox_2d": B["bbox_2d"], "affordance": "hold"}])
    # vision-reasoner answer_format: 2/2 + 1/2 = 1.5; its accuracy raises too (KeyError) -> 0.
    add("bad-item", r1(bad), js([A, B]), "hold", (1, 2.5, 0, 1, 0, 1), (1, 2.5, 1.5, 1, 1, 1), (0, 1.5, 0, 1, 0, 0))
    add("capital-hold", r1(js([pred([105, 105, 205, 205], [160, 160], "Hold")])), sol1, "hold", (1, 3, 3, 1, 0, 1),
        (1, 3, 3, 1, 1, 1), (0, 2, 3, 1, 0, 0))
    # IoU 0.6: [0,0,99,9] vs [25,0,124,9] (750/1250); L1 12.5 -> 0; points 10 apart -> 1.
    add("iou-0.6", r1(js([pred([0, 0, 99, 9], [50, 5])])), js([gt([25, 0, 124, 9], [60, 5])]), "hold",
        (1, 3, 1, 1, 1, 1), (1, 3, 1, 1, 1, 1), (0, 2, 2, 1, 0, 0))
    # A VisionReasoner-style response: 7 in its own profile; the Affordance-R1 profiles see no rethink
    # (think 0), no affordance key (answer 2, affordance 0).
    add("vision-reasoner-format", vr(js([gt([105, 105, 205, 205], [160, 160])])), sol1, "hold", (0, 2, 3, 1, 0, 1),
        (0, 2, 3, 1, 0, 1), (1, 2, 3, 1, 0, 0))
    items = [pred([100, 100, 199, 199], [150, 150])] + [pred([700, 700, 709, 709], [705, 705])] * 120
    add("121-items", r1(js(items)), js([gt([100, 100, 199, 199], [150, 150])]), "hold",
        (1, accumulate([3.0] * 121), 0.025, 1, 0, 0), None, (0, accumulate([2.0] * 121), 0.025, 1, 0, 0))
    rep = "<think>Look. It is a mug. It is a mug. It is a mug.</think>\n<rethink>The handle</rethink>\n<answer>" + js([W_PRED]) + "</answer>"
    add("three-repeats", rep, sol1, "hold", (1, 3, 3, 0, 1, 1), (1, 3, 3, 0, 1, 1), (0, 2, 3, 0, 0, 0))
    # Hungarian 2x3 (greedy gets 3, optimal 4): accuracy 4/3.
    P1, P2 = pred([100, 100, 199, 199], [150, 150]), pred([80, 100, 179, 199], [130, 150])
    G = [gt([100, 100, 199, 199], [150, 150]), gt([120, 100, 219, 199], [170, 150]), gt([500, 500, 599, 599], [550, 550])]
    add("hungarian-2x3", r1(js([P1, P2])), js(G), "hold", (1, 3, 4 / 3, 1, 0, 0), (1, 3, 4 / 3, 1, 1, 0), (0, 2, 4 / 3, 1, 0, 0))

    for i, line in enumerate(lines):
        line["uid"] = "prompt-%d" % (i % 5)  # interleaved groups of 6 for --group-key
    return lines, expect


def group_cases():
    """16 lines, two GRPO groups of 8: varied totals, then 8 identical ones (advantage exactly 0)."""
    lines, _ = build_cases()
    by_id = {l["id"]: l for l in lines}
    first = ["worked", "worked-two-gt", "unparseable", "broken-json", "trailing-space", "object-answer",
             "empty-list", "bad-item"]
    out = [dict(by_id[k]) for k in first] + [dict(by_id["worked"]) for _ in range(8)]
    for i, l in enumerate(out):
        l["row"] = i
    return out


def write_jsonl(path, lines):
    with open(path, "w", encoding="utf-8") as f:
        for l in lines:
            f.write(json.dumps(l, ensure_ascii=False) + "\n")


def read_jsonl(path):
    with open(path, encoding="utf-8") as f:
        return [json.loads(l) for l in f if l.strip()]


def run_reward(aff, *args, check=None):
    p = subprocess.run([aff, "reward", *args], capture_output=True, text=True)
    if check is not None:
        assert p.returncode == check, f"exit {p.returncode} (wanted {check}) for {args}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    return p


def numpy_advantages(totals, groups):
    """(r - mean) / (std_unbiased + 1e-6) per group; groups: a list of index lists."""
    adv = np.zeros(len(totals))
    t = np.asarray(totals, dtype=np.float64)
    for idx in groups:
        g = t[idx]
        adv[idx] = (g - g.mean()) / (g.std(ddof=1) + 1e-6)
    return adv


# ---- the tests ------------------------------------------------------------------------------------

from testlib import case, results  # noqa: E402


def main():
    aff = os.path.join(sys.argv[1], "affordance")
    tmp = tempfile.mkdtemp(prefix="aff_reward_cli_")
    lines, expect = build_cases()
    data = os.path.join(tmp, "rollouts.jsonl")
    write_jsonl(data, lines)
    outs = {}

    def scored(profile, *extra):
        key = (profile,) + extra
        if key not in outs:
            out = os.path.join(tmp, "scored-%s%s.jsonl" % (profile, "".join(x.strip("-") for x in extra)))
            p = run_reward(aff, "--in", data, "--out", out, "--profile", profile, *extra, check=0)
            outs[key] = (read_jsonl(out), p.stderr)
        return outs[key]

    @case
    def output_keeps_fields_and_has_every_term():
        for profile in PROFILES:
            got, _ = scored(profile)
            assert len(got) == len(lines), (profile, len(got), len(lines))
            for src, o in zip(lines, got):
                for k, v in src.items():
                    assert o.get(k) == v, (profile, src["id"], k, o.get(k), v)
                assert set(o["rewards"]) == REWARD_KEYS, (profile, sorted(o["rewards"]))
                assert o["reward_profile"] == profile, o["reward_profile"]
                # vision-reasoner has no affordance term, so no backend: "none".
                allowed = ("none",) if profile == "vision-reasoner" else ("exact", "wordnet", "word2vec")
                assert o["similarity"] in allowed, (profile, o["id"], o["similarity"])
                assert "advantage" not in o  # no grouping asked for
            if profile == "reference":
                assert all(o["similarity"] == "exact" for o in got)  # no --vectors

    @case
    def total_is_the_sum_of_terms():
        for key in [(p,) for p in PROFILES] + [("default", "--no-wordnet")]:
            got, _ = scored(*key)
            profile = key[0]
            for o in got:
                r = o["rewards"]
                assert r["total"] == sum(r[t] for t in TERMS), (profile, o["id"], r)

    @case
    def hand_expected_terms():
        for profile, extra in (("reference", ()), ("vision-reasoner", ()), ("default", ("--no-wordnet",))):
            got, _ = scored(profile, *extra)
            for o, e in zip(got, expect):
                want = e[profile]
                if want is None:
                    continue
                have = tuple(o["rewards"][t] for t in TERMS)
                assert have == tuple(float(x) for x in want), (profile, o["id"], have, want)
                assert o["rewards"]["total"] == sum(float(x) for x in want), (profile, o["id"])
            if profile == "default":
                assert all(o["similarity"] == "exact" for o in got)

    @case
    def vision_reasoner_max_is_7_and_reference_max_10():
        got, _ = scored("vision-reasoner")
        assert max(o["rewards"]["total"] for o in got) == 7.0
        assert all(o["rewards"]["affordance"] == 0 and o["rewards"]["box_num"] == 0 for o in got)
        got, _ = scored("reference")
        assert max(o["rewards"]["total"] for o in got) == 10.0

    @case
    def default_profile_notes_on_unparseable():
        got, _ = scored("default", "--no-wordnet")
        by_id = {o["id"]: o for o in got}
        for k in ("unparseable", "broken-json", "object-answer"):
            assert by_id[k].get("reward_notes"), (k, by_id[k].get("reward_notes"))

    @case
    def summary_on_stderr():
        for profile in PROFILES:
            _, err = scored(profile)
            assert f"{len(lines)} responses" in err, err
            assert profile in err, err
            for t in TERMS + ("total",):
                assert t in err, (t, err)
            assert "format failures" in err, err

    @case
    def group_size_advantages_match_numpy():
        glines = group_cases()
        gpath = os.path.join(tmp, "groups.jsonl")
        write_jsonl(gpath, glines)
        for profile in PROFILES:
            out = os.path.join(tmp, f"groups-{profile}.jsonl")
            run_reward(aff, "--in", gpath, "--out", out, "--profile", profile, "--group-size", "8", check=0)
            got = read_jsonl(out)
            assert len(got) == 16
            assert [o["row"] for o in got] == list(range(16))
            totals = [o["rewards"]["total"] for o in got]
            want = numpy_advantages(totals, [list(range(0, 8)), list(range(8, 16))])
            have = np.array([o["advantage"] for o in got])
            assert np.allclose(have, want, rtol=0, atol=1e-9), (profile, have, want)
            assert all(a == 0.0 for a in have[8:]), have[8:]  # 8 identical totals
            assert len(set(totals[:8])) > 2, totals[:8]  # the first group really varies
            # Hand check of the reference's first group: totals 10, 7.5, 1, 2, 9, 4, 2, 5.5
            if profile == "reference":
                assert totals[:8] == [10.0, 7.5, 1.0, 2.0, 9.0, 4.0, 2.0, 5.5], totals[:8]

    @case
    def group_size_must_divide():
        out = os.path.join(tmp, "nodiv.jsonl")
        p = run_reward(aff, "--in", data, "--out", out, "--profile", "reference", "--group-size", "8")
        assert len(lines) % 8 != 0
        assert p.returncode == 1, (p.returncode, p.stderr)
        assert p.stderr.strip(), "no error message"

    @case
    def group_key_advantages_match_numpy():
        for profile in PROFILES:
            out = os.path.join(tmp, f"bykey-{profile}.jsonl")
            run_reward(aff, "--in", data, "--out", out, "--profile", profile, "--group-key", "uid", check=0)
            got = read_jsonl(out)
            totals = [o["rewards"]["total"] for o in got]
            keys = sorted({o["uid"] for o in got})
            groups = [[i for i, o in enumerate(got) if o["uid"] == k] for k in keys]
            assert all(len(g) >= 2 for g in groups), [len(g) for g in groups]
            want = numpy_advantages(totals, groups)
            have = np.array([o["advantage"] for o in got])
            assert np.allclose(have, want, rtol=0, atol=1e-9), (profile, have - want)
            # Per group the advantages sum to ~0.
            for g in groups:
                assert abs(have[g].sum()) < 1e-9, have[g]

    def bad_file(name, rows):
        path = os.path.join(tmp, name)
        with open(path, "w", encoding="utf-8") as f:
            f.write("".join(r + "\n" for r in rows))
        return path

    good = json.dumps({"response": r1(js([pred([105, 105, 205, 205], [160, 160])])),
                       "solution": js([gt([100, 100, 200, 200], [150, 150])]), "aff_name": "hold"})

    @case
    def malformed_json_line_names_file_and_line():
        path = bad_file("malformed.jsonl", [good, '{"response": "x", "solution": "[]"', good])
        p = run_reward(aff, "--in", path, "--out", os.path.join(tmp, "o1.jsonl"), "--profile", "reference", check=1)
        assert f"{path}:2" in p.stderr, p.stderr

    @case
    def missing_response_names_file_and_line():
        path = bad_file("noresp.jsonl", [good, good, json.dumps({"solution": "[]", "aff_name": "hold"})])
        p = run_reward(aff, "--in", path, "--out", os.path.join(tmp, "o2.jsonl"), check=1)
        assert f"{path}:3" in p.stderr and "response" in p.stderr, p.stderr

    @case
    def missing_solution_names_file_and_line():
        path = bad_file("nosol.jsonl", [json.dumps({"response": "x", "aff_name": "hold"}), good])
        p = run_reward(aff, "--in", path, "--out", os.path.join(tmp, "o3.jsonl"), check=1)
        assert f"{path}:1" in p.stderr and "solution" in p.stderr, p.stderr

    @case
    def no_output_written_on_failure():
        path = bad_file("fail.jsonl", [good, "not json"])
        out = os.path.join(tmp, "never.jsonl")
        run_reward(aff, "--in", path, "--out", out, check=1)
        assert not os.path.exists(out)

    @case
    def skip_bad_goes_on():
        rows = [good, "{not json", json.dumps({"solution": "[]"}), json.dumps({"response": 5, "solution": "[]"}),
                json.dumps({"response": "x"}), good]
        path = bad_file("mixed.jsonl", rows)
        out = os.path.join(tmp, "mixed-out.jsonl")
        p = run_reward(aff, "--in", path, "--out", out, "--profile", "reference", "--skip-bad", check=0)
        got = read_jsonl(out)
        assert len(got) == 2, got
        for o in got:
            assert o["rewards"]["total"] == 10.0, o["rewards"]
        for n in (2, 3, 4, 5):
            assert f"{path}:{n}" in p.stderr, (n, p.stderr)
        assert "2 responses" in p.stderr, p.stderr

    @case
    def unknown_profile_is_a_usage_error():
        p = run_reward(aff, "--in", data, "--out", os.path.join(tmp, "o4.jsonl"), "--profile", "bogus")
        assert p.returncode != 0, p.returncode

    print(f"{results['passed']} passed, {results['failed']} failed")
    return 1 if results["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
