"""Tests of the `affordance_reward` Python module (native/python): for the inputs of
test_reward_cli.py, compute_score must return exactly the numbers the `affordance reward` CLI writes,
for every profile; plus the dict's keys, profile names, errors and grpo_advantages.

usage: test_python_module.py MODULE_DIR [BUILD_BIN_DIR]   (Debian's /usr/bin/python3 + python3-numpy;
BUILD_BIN_DIR defaults to MODULE_DIR/../bin)"""
import json
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import test_reward_cli as rc  # noqa: E402  (the shared case builder)

MODULE_DIR = os.path.abspath(sys.argv[1])
BIN_DIR = os.path.abspath(sys.argv[2]) if len(sys.argv) > 2 else os.path.join(os.path.dirname(MODULE_DIR), "bin")
sys.path.insert(0, MODULE_DIR)
import affordance_reward  # noqa: E402

AFF = os.path.join(BIN_DIR, "affordance")
from testlib import case, results  # noqa: E402
tmp = tempfile.mkdtemp(prefix="aff_reward_py_")
LINES, EXPECT = rc.build_cases()
DATA = os.path.join(tmp, "rollouts.jsonl")
rc.write_jsonl(DATA, LINES)


def solution_text(line):
    s = line["solution"]
    return s if isinstance(s, str) else json.dumps(s)  # the CLI accepts a JSON list too


def cli_scored(profile, path=DATA, *extra):
    out = os.path.join(tmp, f"cli-{profile}-{os.path.basename(path)}")
    rc.run_reward(AFF, "--in", path, "--out", out, "--profile", profile, *extra, check=0)
    return rc.read_jsonl(out)


@case
def module_is_the_one_built_here():
    assert os.path.dirname(os.path.abspath(affordance_reward.__file__)) == MODULE_DIR, affordance_reward.__file__


@case
def compute_score_equals_cli_for_every_profile():
    for profile in rc.PROFILES:
        cli = cli_scored(profile)
        assert len(cli) == len(LINES)
        for line, o in zip(LINES, cli):
            d = affordance_reward.compute_score(line["response"], solution_text(line), line["aff_name"], profile=profile)
            for k in rc.REWARD_KEYS:
                assert d[k] == o["rewards"][k], (profile, line["id"], k, d[k], o["rewards"][k])
                assert isinstance(d[k], float), (k, type(d[k]))
            assert d["overall"] == d["total"], d
            assert d["profile"] == profile, d
            assert d["similarity"] == o["similarity"], (profile, line["id"], d["similarity"], o["similarity"])


@case
def hand_expected_reference_and_vision_reasoner():
    for profile in ("reference", "vision-reasoner"):
        for line, e in zip(LINES, EXPECT):
            want = e[profile]
            if want is None:
                continue
            d = affordance_reward.compute_score(line["response"], solution_text(line), line["aff_name"], profile)
            have = tuple(d[t] for t in rc.TERMS)
            assert have == tuple(float(x) for x in want), (profile, line["id"], have, want)


@case
def default_profile_is_the_default_and_keywords_work():
    line = LINES[0]
    a = affordance_reward.compute_score(line["response"], solution_text(line), line["aff_name"])
    b = affordance_reward.compute_score(predict_str=line["response"], ground_truth=solution_text(line),
                                        aff_name=line["aff_name"], profile="default", vectors=None)
    assert a == b, (a, b)
    assert a["profile"] == "default"
    assert a["similarity"] in ("wordnet", "exact"), a["similarity"]


@case
def dict_keys():
    d = affordance_reward.compute_score(rc.r1("[]"), "[]", "hold", profile="reference")
    assert set(d) == rc.REWARD_KEYS | {"overall", "similarity", "profile"}, sorted(d)
    assert d["similarity"] == "exact"
    # The worked example of affordance-r1.md section 4: 10.
    resp = rc.r1(rc.js([rc.pred([105, 105, 205, 205], [160, 160])]))
    d = affordance_reward.compute_score(resp, rc.js([rc.gt([100, 100, 200, 200], [150, 150])]), "hold", "reference")
    assert d["total"] == 10.0 and d["overall"] == 10.0 and d["accuracy"] == 3.0, d


@case
def profile_names():
    for p in rc.PROFILES:
        assert affordance_reward.compute_score("x", "[]", "hold", profile=p)["profile"] == p
    for bad in ("bogus", "Reference", "vision_reasoner", ""):
        try:
            affordance_reward.compute_score("x", "[]", "hold", profile=bad)
        except ValueError:
            continue
        raise AssertionError(f"profile {bad!r} did not raise ValueError")


@case
def unicode_and_odd_text_do_not_crash():
    for text in ("", "\u00e9\u3000.\u3000.", "<answer>\u00e9</answer>", "<answer>" + "[" * 5000 + "</answer>"):
        d = affordance_reward.compute_score(text, "[]", "hold", "reference")
        assert d["total"] == sum(d[t] for t in rc.TERMS), d


@case
def grpo_advantages_match_numpy_and_cli():
    r = [10.0, 7.5, 1.0, 2.0, 9.0, 4.0, 2.0, 5.5, 3.0, 3.0, 3.0, 3.0]
    a = affordance_reward.grpo_advantages(r, 4)
    want = rc.numpy_advantages(r, [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11]])
    assert len(a) == len(r)
    assert np.allclose(a, want, rtol=0, atol=1e-9), (a, want)
    assert a[8:] == [0.0] * 4, a[8:]
    try:
        affordance_reward.grpo_advantages([1.0, 2.0, 3.0], 2)
    except ValueError:
        pass
    else:
        raise AssertionError("3 rewards in groups of 2 did not raise ValueError")
    # The same numbers as the CLI's --group-size 8 (both use the engine's grpo_advantages).
    gpath = os.path.join(tmp, "groups.jsonl")
    rc.write_jsonl(gpath, rc.group_cases())
    for profile in rc.PROFILES:
        cli = cli_scored(profile, gpath, "--group-size", "8")
        totals = [o["rewards"]["total"] for o in cli]
        assert affordance_reward.grpo_advantages(totals, 8) == [o["advantage"] for o in cli], profile


print(f"{results['passed']} passed, {results['failed']} failed")
sys.exit(1 if results["failed"] else 0)
