"""EasyR1 / verl custom reward function backed by Affordance Studio's C++ reward.

Example EasyR1 config (worker.reward section):

    worker:
      reward:
        reward_type: batch
        reward_function: /path/to/affordance-studio/tools/easyr1_reward.py:compute_score

Environment (all optional):
    AFF_STUDIO_PYTHON    folder holding affordance_reward*.so (default: ../build/python next to this file)
    AFF_REWARD_PROFILE   reference | default | vision-reasoner (default: default)
    AFF_REWARD_VECTORS   a word2vec file, e.g. GoogleNews-vectors-negative300.bin (loaded once)

Each reward input is a dict with "response" and "ground_truth". The ground truth is either a JSON
object string {"solution": "[{\"bbox_2d\": ..., \"point_2d\": ...}]", "aff_name": "hold"} or the
solution string itself, with "aff_name" as a separate key of the reward input. The function returns,
per input, the breakdown dict with "overall" (the total) as EasyR1 expects."""
import json
import os
import sys

_here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.environ.get("AFF_STUDIO_PYTHON", os.path.join(_here, "..", "build", "python")))
import affordance_reward  # noqa: E402

_PROFILE = os.environ.get("AFF_REWARD_PROFILE", "default")
_VECTORS = os.environ.get("AFF_REWARD_VECTORS") or None


def _split_ground_truth(item):
    gt = item.get("ground_truth", "")
    aff = item.get("aff_name", "")
    if isinstance(gt, dict):
        return json.dumps(gt.get("solution", [])) if not isinstance(gt.get("solution"), str) else gt["solution"], gt.get("aff_name", aff)
    if isinstance(gt, str):
        try:
            parsed = json.loads(gt)
        except ValueError:
            return gt, aff
        if isinstance(parsed, dict) and "solution" in parsed:
            sol = parsed["solution"]
            return (sol if isinstance(sol, str) else json.dumps(sol)), parsed.get("aff_name", aff)
    return gt, aff


def _score(item):
    solution, aff_name = _split_ground_truth(item)
    return affordance_reward.compute_score(item["response"], solution, aff_name, profile=_PROFILE, vectors=_VECTORS)


def compute_score(reward_inputs, **_unused):
    """Batch form (a list of dicts) or sequential form (one dict)."""
    if isinstance(reward_inputs, dict):
        return _score(reward_inputs)
    return [_score(item) for item in reward_inputs]
