"""tools/easyr1_reward.py, the EasyR1 custom-reward hook: batch and sequential forms, both ground-truth
layouts, and the same numbers as the module it wraps.

usage: test_easyr1_adapter.py BUILD_PYTHON_DIR"""
import importlib.util
import json
import os
import sys

os.environ["AFF_STUDIO_PYTHON"] = sys.argv[1]
os.environ["AFF_REWARD_PROFILE"] = "reference"
here = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("easyr1_reward", os.path.join(here, "..", "..", "tools", "easyr1_reward.py"))
adapter = importlib.util.module_from_spec(spec)
spec.loader.exec_module(adapter)
import affordance_reward  # noqa: E402  (the adapter put it on sys.path)

passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL", what)


good = ('<think>the handle is for holding.</think>\n<rethink>yes, the handle.</rethink>\n'
        '<answer>[{"bbox_2d": [105,105,205,205], "point_2d": [160,160], "affordance": "hold"}]</answer>')
solution = '[{"bbox_2d": [100,100,200,200], "point_2d": [150,150]}]'
want = affordance_reward.compute_score(good, solution, "hold", profile="reference")
check(want["total"] == 10.0, f"the worked example totals 10, got {want['total']}")

# Sequential form, ground truth as a JSON object string.
one = adapter.compute_score({"response": good, "ground_truth": json.dumps({"solution": solution, "aff_name": "hold"})})
check(one["overall"] == want["total"] and one["profile"] == "reference", f"sequential: {one}")
# Batch form, plain solution string with aff_name beside it, and a dict ground truth.
batch = adapter.compute_score([
    {"response": good, "ground_truth": solution, "aff_name": "hold"},
    {"response": good, "ground_truth": {"solution": json.loads(solution), "aff_name": "hold"}},
    {"response": "no tags at all", "ground_truth": solution, "aff_name": "hold"},
])
check(len(batch) == 3, "batch length")
check(batch[0]["overall"] == 10.0 and batch[1]["overall"] == 10.0, f"batch scores {batch[:2]}")
# Reference quirk 3: an unparseable response keeps non_repeat = 1.
check(batch[2]["overall"] == 1.0 and batch[2]["non_repeat"] == 1.0, f"unparseable: {batch[2]}")
# A wrong affordance loses the affordance term only.
other = adapter.compute_score({"response": good, "ground_truth": solution, "aff_name": "cut"})
check(other["overall"] == 9.0 and other["affordance"] == 0.0, f"wrong affordance: {other}")

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
