"""`affordance engine` runs its segment and eval steps in-process: traced with strace (execve), the loop
on the bundled sample starts no program after the engine itself, and what those steps wrote is
byte-identical to what `affordance segment` and `affordance eval` write when run on their own with the
same options (the engine's documented invocation of them, docs/engine.md)."""
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from testlib import case, finish, runner  # noqa: E402

AFF = os.path.join(sys.argv[1], "affordance")
SRC = os.path.abspath(sys.argv[2])
SAMPLE = os.path.join(SRC, "assets", "sample")
TMP = tempfile.mkdtemp(prefix="aff_engine_inproc_")
run = runner(AFF)


def write_config(name, work):
    cfg = os.path.join(TMP, name)
    json.dump({"format": "affordance-studio/engine", "version": 1, "work_dir": work,
               "infer": {"recorded": os.path.join(SAMPLE, "predictions.jsonl")},
               "segment": {"segmenter": "grabcut", "threads": 2}, "reward": {"profile": "reference"},
               "judge": {"policy": "accept=7,reject=3"}}, open(cfg, "w"))
    return cfg


@case
def engine_loop_execs_no_program_of_its_own():
    assert shutil.which("strace"), "strace is needed (tools/setup.sh installs it)"
    cfg = write_config("engine.json", os.path.join(TMP, "traced"))
    trace = os.path.join(TMP, "execve.txt")
    p = subprocess.run(["strace", "-f", "-qq", "-e", "trace=execve,fork,vfork,clone,clone3", "-o", trace, AFF,
                        "engine", "--data", SAMPLE, "--config", cfg], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    lines = open(trace).read().splitlines()
    execs = [l for l in lines if "execve(" in l]
    # a new process is a fork/vfork, or a clone without CLONE_THREAD (threads are the segment workers)
    procs = [l for l in lines if any(k in l for k in ("fork(", "clone(", "clone3(")) and "CLONE_THREAD" not in l]
    threads = [l for l in lines if "CLONE_THREAD" in l]
    # strace itself starts the engine: exactly one execve (of our binary), and no process after it
    assert len(execs) == 1 and execs[0].split('"')[1].endswith("affordance"), "\n".join(execs)
    assert procs == [], "\n".join(procs)
    assert threads, "the trace sees threads (the segment workers), so it would see a fork too"
    steps = {s["step"]: s for s in json.load(open(os.path.join(TMP, "traced", "summary.json")))["steps"]}
    assert steps["segment"]["status"] == "ran" and steps["eval"]["status"] == "ran", steps
    # what a person saw of the steps is what the commands print
    n = sum(1 for l in open(os.path.join(SAMPLE, "predictions.jsonl")) if l.strip())
    assert f"affordance segment: {n} lines ->" in p.stderr, p.stderr
    assert "affordance eval:" in p.stdout and "gIoU" in p.stdout, p.stdout


@case
def engine_steps_write_what_the_commands_write():
    work = os.path.join(TMP, "traced")
    seg = os.path.join(TMP, "alone_segmented.jsonl")
    run("segment", "--data", SAMPLE, "--pred", os.path.join(work, "predictions.jsonl"), "--segmenter", "grabcut",
        "--out", seg, "--skip-bad", "--threads", "2", check=0)
    assert open(seg, "rb").read() == open(os.path.join(work, "segmented.jsonl"), "rb").read()
    ev, per = os.path.join(TMP, "alone_eval.json"), os.path.join(TMP, "alone_per.jsonl")
    run("eval", "--data", SAMPLE, "--pred", os.path.join(work, "segmented.jsonl"), "--json", ev,
        "--per-sample", per, "--empty-both", "zero", check=0)
    assert open(ev, "rb").read() == open(os.path.join(work, "eval.json"), "rb").read()
    assert open(per, "rb").read() == open(os.path.join(work, "per_sample.jsonl"), "rb").read()


shutil.rmtree(TMP, ignore_errors=True)
finish()
