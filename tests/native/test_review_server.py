"""Integration tests of `affordance review` (docs/review.md): the real server process on a copy of the
bundled sample with GrabCut-segmented predictions, every endpoint, the decisions journal under kill -9 and
under two concurrent servers, the token, bad posts, the static files, SAM embeddings with the tiny test
models of tools/gen_test_models.py, the export, and the native window under xvfb-run.

Expected values come from the files themselves (the sample's lines, decoded with coco_ref.py), from
`affordance eval --per-sample` (the IoU the brief asks to match), and from the documented formats.

usage: test_review_server.py BUILD_BIN_DIR SOURCE_DIR SCRATCH_DIR [SAM_MODELS_DIR]   (Debian's python3 + numpy)
"""
import http.client
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import threading
import time
import urllib.parse

import numpy as np

import coco_ref as ref
from testlib import case, finish

BIN = sys.argv[1]
AFF = os.path.join(BIN, "affordance")
SRC = sys.argv[2]
SCRATCH = sys.argv[3]
SAM_MODELS = sys.argv[4] if len(sys.argv) > 4 and sys.argv[4] else None
SAMPLE = os.path.join(SRC, "assets", "sample")

shutil.rmtree(SCRATCH, ignore_errors=True)
os.makedirs(SCRATCH)
servers = []  # every process started, killed at the end


def read_jsonl(path):
    return [json.loads(l) for l in open(path) if l.strip()]


def run(*args, check=0):
    p = subprocess.run([AFF, *args], capture_output=True, text=True, timeout=120)
    assert check is None or p.returncode == check, f"exit {p.returncode} for {args}\n{p.stdout}\n{p.stderr}"
    return p


def fresh_dataset(name):
    d = os.path.join(SCRATCH, name)
    shutil.copytree(SAMPLE, d)
    shutil.rmtree(os.path.join(d, "review"), ignore_errors=True)
    return d


URL_LINE = re.compile(r"^affordance review: (http://127\.0\.0\.1:(\d+)/)(\?token=(\S+))?$")


class server:
    def __init__(self, *args, data, expect_url=True):
        self.p = subprocess.Popen([AFF, "review", "--data", data, "--port", "0", *args], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        servers.append(self.p)
        self.token = None
        if not expect_url:
            return
        line = self.p.stdout.readline().rstrip("\n")
        m = URL_LINE.match(line)
        if not m:
            self.p.kill()
            raise AssertionError(f"no URL line on stdout, got {line!r}; stderr: {self.p.stderr.read()}")
        self.port = int(m.group(2))
        self.token = m.group(4)

    def request(self, method, path, body=None, headers=None, token=True):
        h = dict(headers or {})
        if token and self.token:
            h["X-Affordance-Token"] = self.token
        if isinstance(body, (dict, list)):
            body = json.dumps(body)
            h.setdefault("Content-Type", "application/json")
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=30)
        c.request(method, path, body=body, headers=h)
        r = c.getresponse()
        data = r.read()
        c.close()
        return r.status, {k.lower(): v for k, v in r.getheaders()}, data

    def get_json(self, path, want=200):
        st, h, b = self.request("GET", path)
        assert st == want, f"GET {path}: {st} (wanted {want}): {b[:300]!r}"
        assert h["content-type"].startswith("application/json"), h["content-type"]
        return json.loads(b)

    def post(self, path, body):
        st, h, b = self.request("POST", path, body)
        return st, json.loads(b) if b else None

    def stop(self, sig=signal.SIGTERM):
        self.p.send_signal(sig)
        self.p.wait(timeout=20)
        self.p.stdout.close()
        self.p.stderr.close()


# --- fixtures: a copy of the sample, its responses segmented with GrabCut (items + item_masks), a judge
# verdict and a reward on some lines, and eval's per-sample IoUs ----------------------------------------

DS = fresh_dataset("ds")
SEG = os.path.join(SCRATCH, "seg.jsonl")
run("segment", "--segmenter", "grabcut", "--data", DS, "--pred", os.path.join(DS, "predictions.jsonl"), "--out", SEG)
PRED = os.path.join(DS, "predictions-reviewed.jsonl")
JUDGED = {}
with open(PRED, "w") as f:
    for k, l in enumerate(read_jsonl(SEG)):
        if k % 3 == 0:
            l["judge"] = {"verdict": ["accept", "reject", "needs_fix"][k % 9 // 3], "score": k / 20, "reason": f"r{k}"}
            l["reward"] = {"total": 1.5 + k / 8, "terms": {"format": 1.0, "iou": 0.5 + k / 8}}
            JUDGED[l["id"]] = l
        f.write(json.dumps(l) + "\n")
PER = os.path.join(SCRATCH, "per.jsonl")
run("eval", "--data", DS, "--pred", PRED, "--per-sample", PER)
PER_SAMPLE = {r["id"]: r for r in read_jsonl(PER)}
SAMPLES = read_jsonl(os.path.join(DS, "samples.jsonl"))
PREDS = {l["id"]: l for l in read_jsonl(PRED)}
SRV = server("--pred", PRED, "--user", "tester", data=DS)


@case
def info_names_the_dataset_and_the_journal():
    j = SRV.get_json("/api/info")
    assert j["format"] == "affordance-studio/review-api" and j["version"] == 1, j
    assert j["samples"] == len(SAMPLES) and j["predictions"] == PRED and j["user"] == "tester", j
    assert j["journal"] == os.path.join(DS, "review", "decisions.jsonl"), j["journal"]
    assert os.path.isfile(j["journal"]), "the journal file is created at start"
    assert j["sam"] is None and j["token_required"] is False and j["last_seq"] == 0, j


@case
def rows_carry_eval_iou_judge_reward_and_items():
    rows = SRV.get_json("/api/samples")["rows"]
    # Chromium asks for br/gzip; the JSON must come back plain (Debian's httplib would otherwise spend
    # seconds on maximum-quality Brotli for 10,000 rows).
    st, h, b = SRV.request("GET", "/api/samples", headers={"Accept-Encoding": "br, gzip, deflate"})
    assert st == 200 and "content-encoding" not in h and json.loads(b)["rows"] == rows, h
    assert [r["id"] for r in rows] == [s["id"] for s in SAMPLES], "dataset order"
    for i, (r, s) in enumerate(zip(rows, SAMPLES)):
        assert r["index"] == i and r["width"] == s["width"] and r["height"] == s["height"], r
        for k in ("object", "part", "affordance", "instruction"):
            assert r[k] == s.get(k, ""), (k, r[k])
        p = PREDS.get(s["id"])
        if p is None:
            assert r["iou"] is None and r["items"] == 0 and r["judge"] == "" and r["reward"] is None, r
            assert PER_SAMPLE[s["id"]]["missing"], "eval calls it missing"
            continue
        assert r["iou"] == PER_SAMPLE[s["id"]]["iou"], (s["id"], r["iou"], PER_SAMPLE[s["id"]]["iou"])
        assert r["items"] == len(p["item_masks"]), (s["id"], r["items"])
        if s["id"] in JUDGED:
            assert r["judge"] == p["judge"]["verdict"] and r["reward"] == p["reward"]["total"], r
        else:
            assert r["judge"] == "" and r["reward"] is None, r
    assert any(r["iou"] is None for r in rows) and sum(r["iou"] is not None for r in rows) >= 10


@case
def sample_endpoint_gives_lines_gt_union_and_eval():
    for s in SAMPLES:
        j = SRV.get_json("/api/sample?id=" + urllib.parse.quote(s["id"]))
        assert j["sample"] == s, s["id"]
        assert j["prediction"] == PREDS.get(s["id"]), s["id"]
        gt = ref.obj_to_mask(j["gt"])
        assert j["gt"]["size"] == [s["height"], s["width"]], j["gt"]["size"]
        parts = s["gt"]["masks"]
        if all(isinstance(m, dict) for m in parts):
            want = np.zeros((s["height"], s["width"]), bool)
            for m in parts:
                want |= ref.obj_to_mask(m).astype(bool)
            assert (gt.astype(bool) == want).all(), f"GT union of {s['id']}"
        per = PER_SAMPLE[s["id"]]
        assert int(gt.astype(bool).sum()) == per["gt_area"], s["id"]
        if s["id"] in PREDS:
            e = j["eval"]
            for k in ("iou", "intersection", "union", "gt_area", "pred_area"):
                assert e[k] == per[k], (s["id"], k, e[k], per[k])
        else:
            assert j["eval"] is None and j["prediction"] is None
        if s["id"] in JUDGED:
            assert j["reward"] == PREDS[s["id"]]["reward"], j["reward"]
    st, _, b = SRV.request("GET", "/api/sample?id=no_such_sample")
    assert st == 404 and json.loads(b)["error"]["code"] == "unknown_id", (st, b)
    st, _, b = SRV.request("GET", "/api/sample")
    assert st == 400 and json.loads(b)["error"]["field"] == "id", (st, b)


@case
def image_bytes_and_type():
    s = SAMPLES[0]
    st, h, b = SRV.request("GET", "/api/image?id=" + s["id"])
    assert st == 200 and h["content-type"] == "image/png", (st, h)
    assert b == open(os.path.join(DS, s["image"]), "rb").read()


def decision(sid, verdict, item=-1, **kw):
    d = {"id": sid, "item": item, "verdict": verdict}
    d.update(kw)
    return d


@case
def decisions_append_and_replay_since():
    before = SRV.get_json("/api/decisions")["last_seq"]
    st, a = SRV.post("/api/decisions", decision("mug_handle", "accept", note="good"))
    assert st == 200 and len(a["seq"]) == 1 and a["last_seq"] == a["seq"][0] == before + 1, a
    batch = {"decisions": [decision("knife_handle", "reject", client="tab-1"),
                           decision("scissors_handles", "needs_fix", item=1, user="alice", time_ms=1234)]}
    st, b = SRV.post("/api/decisions", batch)
    assert st == 200 and b["seq"] == [before + 2, before + 3] and b["last_seq"] == before + 3, b
    got = SRV.get_json(f"/api/decisions?since={before}")
    assert got["last_seq"] == before + 3 and [d["seq"] for d in got["decisions"]] == [before + 1, before + 2, before + 3]
    d1, d2, d3 = got["decisions"]
    assert d1["id"] == "mug_handle" and d1["verdict"] == "accept" and d1["note"] == "good" and d1["item"] == -1
    assert d1["user"] == "tester" and abs(d1["time_ms"] - time.time() * 1000) < 60000, "server fills user and time"
    assert d2["client"] == "tab-1" and d3["user"] == "alice" and d3["time_ms"] == 1234 and d3["item"] == 1
    assert SRV.get_json(f"/api/decisions?since={before + 3}")["decisions"] == []
    lines = read_jsonl(os.path.join(DS, "review", "decisions.jsonl"))
    assert lines[-3:] == got["decisions"], "the answer is the journal's lines"
    # a fixed mask of the right size is accepted and kept
    s = next(s for s in SAMPLES if s["id"] == "mug_handle")
    m = np.zeros((s["height"], s["width"]), np.uint8)
    m[10:20, 30:45] = 1
    st, c = SRV.post("/api/decisions", decision("mug_handle", "accept", item=0, mask=ref.rle_obj(m), mask_source="brush"))
    assert st == 200, c
    last = SRV.get_json(f"/api/decisions?since={before + 3}")["decisions"][0]
    assert (ref.obj_to_mask(last["mask"]) == m).all() and last["mask_source"] == "brush"


@case
def bad_posts_are_400_naming_the_field():
    before = SRV.get_json("/api/decisions")["last_seq"]
    s = next(s for s in SAMPLES if s["id"] == "mug_handle")
    wrong = ref.rle_obj(np.zeros((s["height"] + 1, s["width"]), np.uint8))
    n_items = len(PREDS["mug_handle"]["item_masks"])
    cases = [
        (decision("nope", "accept"), "id", "nope"),
        ({"verdict": "accept"}, "id", "missing"),
        (decision("mug_handle", "accept", item=n_items), "item", "out of range"),
        (decision("mug_handle", "accept", item=-2), "item", "out of range"),
        (decision("spoon_handle", "accept", item=0), "item", "0 answer item"),  # no prediction: no items
        (decision("mug_handle", "maybe"), "verdict", "maybe"),
        ({"id": "mug_handle"}, "verdict", "missing"),
        (decision("mug_handle", "accept", mask=wrong), "mask.size", "[481, 640]"),
        (decision("mug_handle", "accept", mask={"size": [480, 640], "counts": [5]}), "mask", ""),
        (decision("mug_handle", "accept", note=5), "note", "string"),
        ({"decisions": [decision("mug_handle", "accept"), decision("mug_handle", "accept", item=99)]},
         "decisions[1].item", "out of range"),
    ]
    for body, field, words in cases:
        st, j = SRV.post("/api/decisions", body)
        assert st == 400, (body, st, j)
        e = j["error"]
        assert e["field"].startswith(field) and field in e["message"] and words in e["message"], (field, e)
    st, _, b = SRV.request("POST", "/api/decisions", "{not json", {"Content-Type": "application/json"})
    assert st == 400 and json.loads(b)["error"]["code"] == "parse_error"
    st, _, b = SRV.request("GET", "/api/decisions?since=x")
    assert st == 400 and json.loads(b)["error"]["field"] == "since"
    assert SRV.get_json("/api/decisions")["last_seq"] == before, "a refused batch appends nothing"
    st, _, b = SRV.request("GET", "/api/no_such_endpoint")
    assert st == 404 and "no such endpoint" in json.loads(b)["error"]["message"]


def journal_lines(d):
    text = open(os.path.join(d, "review", "decisions.jsonl")).read()
    assert text == "" or text.endswith("\n"), "every line is complete"
    return [json.loads(l) for l in text.splitlines() if l.strip()]


@case
def kill_9_while_posting_loses_nothing_acknowledged():
    d = fresh_dataset("ds-kill")
    acked = []
    for round_ in range(3):
        s = server(data=d)
        stop = threading.Event()

        def poster():
            k = 0
            while not stop.is_set():
                note = f"r{round_}-{k}"
                try:
                    st, j = s.post("/api/decisions", decision(SAMPLES[k % len(SAMPLES)]["id"], "accept", note=note))
                except (ConnectionError, http.client.HTTPException, OSError):
                    return  # the server died mid-request: not acknowledged
                if st == 200:
                    acked.append((j["seq"][0], note))
                k += 1

        t = threading.Thread(target=poster)
        t.start()
        time.sleep(0.4 + 0.15 * round_)
        s.p.send_signal(signal.SIGKILL)
        s.p.wait()
        stop.set()
        t.join()
    assert len(acked) > 20, f"only {len(acked)} decisions were acknowledged"
    s = server(data=d)
    got = s.get_json("/api/decisions?since=0")["decisions"]
    seqs = [x["seq"] for x in got]
    assert all(a < b for a, b in zip(seqs, seqs[1:])), "seqs strictly increase"
    have = {(x["seq"], x["note"]) for x in got}
    lost = [a for a in acked if a not in have]
    assert not lost, f"{len(lost)} acknowledged decisions lost, e.g. {lost[:3]}"
    assert [x["seq"] for x in journal_lines(d)] == seqs, "the file parses line by line, same lines"
    s.stop()


@case
def torn_tail_is_cut_on_the_next_append():
    d = fresh_dataset("ds-torn")
    s = server(data=d)
    assert s.post("/api/decisions", decision("mug_handle", "accept"))[0] == 200
    s.stop()
    path = os.path.join(d, "review", "decisions.jsonl")
    with open(path, "a") as f:
        f.write('{"v":1,"seq":2,"id":"mug_ha')  # a writer killed mid-line
    s = server(data=d)
    assert s.get_json("/api/decisions")["last_seq"] == 1, "the torn line is not a decision"
    st, j = s.post("/api/decisions", decision("knife_handle", "reject"))
    assert st == 200 and j["seq"] == [2], j
    lines = journal_lines(d)
    assert [(x["seq"], x["id"]) for x in lines] == [(1, "mug_handle"), (2, "knife_handle")], lines
    s.stop()


@case
def two_servers_on_one_dataset_lose_and_tear_nothing():
    d = fresh_dataset("ds-two")
    a, b = server("--user", "a", data=d), server("--user", "b", data=d)
    n = 60
    acked = {"a": [], "b": []}

    def poster(srv, name):
        for k in range(n):
            body = decision(SAMPLES[k % len(SAMPLES)]["id"], "accept", note=f"{name}{k}")
            if k % 10 == 0:
                body = {"decisions": [body, decision("mug_handle", "reject", note=f"{name}{k}x")]}
            st, j = srv.post("/api/decisions", body)
            assert st == 200, j
            acked[name] += j["seq"]

    ts = [threading.Thread(target=poster, args=(srv, nm)) for srv, nm in ((a, "a"), (a, "a"), (b, "b"), (b, "b"))]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    lines = journal_lines(d)
    total = 4 * (n + n // 10)
    assert len(lines) == total, (len(lines), total)
    seqs = [x["seq"] for x in lines]
    assert seqs == list(range(1, total + 1)), "unique seqs, in file order"
    assert sorted(acked["a"] + acked["b"]) == seqs, "each acknowledged seq is one line"
    for srv in (a, b):  # each server sees the other's lines
        got = srv.get_json("/api/decisions?since=0")
        assert got["last_seq"] == total and [x["seq"] for x in got["decisions"]] == seqs
    assert {x["user"] for x in lines} == {"a", "b"}
    a.stop()
    b.stop()


@case
def token_is_enforced_with_host():
    s = server("--host", "127.0.0.1", "--token", "s3cret", data=DS)
    assert s.token == "s3cret", "the URL carries ?token="
    st, _, b = s.request("GET", "/api/info", token=False)
    assert st == 401 and json.loads(b)["error"]["message"], st
    st, _, _ = s.request("GET", "/api/info", headers={"X-Affordance-Token": "wrong"}, token=False)
    assert st == 401
    assert s.get_json("/api/info")["token_required"] is True
    st, _, _ = s.request("GET", "/api/samples?token=s3cret", token=False)
    assert st == 200
    st, h, _ = s.request("GET", "/?token=s3cret", token=False)
    assert st == 200 and "aff_token=s3cret" in h.get("set-cookie", ""), h
    st, _, _ = s.request("GET", "/api/info", headers={"Cookie": "x=1; aff_token=s3cret"}, token=False)
    assert st == 200
    st, _, _ = s.request("POST", "/api/decisions", decision("mug_handle", "accept"), token=False)
    assert st == 401
    s.stop()
    s = server("--host", "127.0.0.1", data=DS)
    assert s.token and re.fullmatch(r"[0-9a-f]{32}", s.token), s.token
    assert s.request("GET", "/api/info", token=False)[0] == 401 and s.get_json("/api/info")["samples"] == len(SAMPLES)
    s.stop()


@case
def loopback_server_refuses_foreign_host_and_origin():
    st, _, _ = SRV.request("GET", "/api/info", headers={"Host": "evil.example:80"})
    assert st == 403
    st, _, _ = SRV.request("POST", "/api/decisions", decision("mug_handle", "accept"),
                           headers={"Origin": "http://evil.example"})
    assert st == 403
    st, _, _ = SRV.request("GET", "/api/info", headers={"Origin": f"http://127.0.0.1:{SRV.port}"})
    assert st == 200


@case
def static_files_types_and_missing_bundle():
    web = os.path.join(SCRATCH, "web")
    os.makedirs(os.path.join(web, "ort"))
    files = {"index.html": b"<!doctype html><title>studio</title>", "studio.js": b"var x = 1;",
             "studio.wasm": b"\0asm\1\0\0\0", "ort/ort-wasm-simd-threaded.mjs": b"export {};",
             "ort/ort-wasm-simd-threaded.wasm": b"\0asm"}
    for k, v in files.items():
        open(os.path.join(web, k), "wb").write(v)
    s = server("--web", web, data=DS)
    types = {"index.html": "text/html", "studio.js": "application/javascript", "studio.wasm": "application/wasm",
             "ort/ort-wasm-simd-threaded.mjs": "application/javascript", "ort/ort-wasm-simd-threaded.wasm": "application/wasm"}
    for k, t in types.items():
        st, h, b = s.request("GET", "/" + k)
        assert st == 200 and b == files[k] and h["content-type"].startswith(t), (k, st, h["content-type"])
    st, h, b = s.request("GET", "/")
    assert st == 200 and b == files["index.html"] and "no-store" in h["cache-control"], h
    assert h.get("cross-origin-opener-policy") == "same-origin", "cross-origin isolated (threads for ORT-web)"
    st, _, _ = s.request("GET", "/../samples.jsonl")
    assert st == 404
    st, _, _ = s.request("GET", "/%2e%2e/samples.jsonl")
    assert st == 404
    s.stop()
    env = dict(os.environ, AFF_STUDIO_DIR=os.path.join(SCRATCH, "no-such-bundle"))
    p = subprocess.Popen([AFF, "review", "--data", DS, "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=env)
    servers.append(p)
    port = int(URL_LINE.match(p.stdout.readline().strip()).group(2))
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    c.request("GET", "/")
    r = c.getresponse()
    page = r.read().decode()
    assert r.status == 200 and "tools/build.sh wasm" in page and "no-such-bundle" in page, page
    p.terminate()
    p.wait()


@case
def startup_errors_are_clear():
    p = run("review", "--data", os.path.join(SCRATCH, "nowhere"), "--port", "0", check=1)
    assert "nowhere" in p.stderr and p.stdout == "", p.stderr
    p = run("review", "--data", DS, "--sam", "grabcut", "--port", "0", check=2)
    assert "--sam" in p.stderr and "GrabCut" in p.stderr, p.stderr
    p = run("review", "--data", DS, "--sam", "sam2:/no/enc.onnx,/no/dec.onnx", "--port", "0", check=1)
    assert "/no/enc.onnx" in p.stderr, p.stderr
    # the port of a running server is refused with what to do
    p = run("review", "--data", DS, "--port", str(SRV.port), check=1)
    assert str(SRV.port) in p.stderr and "--port 0" in p.stderr, p.stderr
    st, _, b = SRV.request("GET", "/api/embedding?id=mug_handle")
    assert st == 404 and "--sam" in json.loads(b)["error"]["message"]


@case
def journal_problems_are_named_at_start_and_the_journal_is_untouched():
    d = fresh_dataset("journal_problems")
    os.makedirs(os.path.join(d, "review"))
    j = os.path.join(d, "review", "decisions.jsonl")
    text = ('{"v":1,"seq":1,"id":"mug_handle","item":-1,"verdict":"accept","time_ms":1}\n'
            '{"v":1,"seq":2,"id":"mug_handle","item":-1,"verdict":"maybe","time_ms":2}\n'
            '{"v":1,"seq":3,"id":"not_in_this_dataset","item":-1,"verdict":"reject","time_ms":3}\n')
    open(j, "w").write(text)
    s = server(data=d)
    rows = s.get_json("/api/decisions")
    s.stop()
    # the start-up warnings, read from a short run of the same server
    q = subprocess.Popen([AFF, "review", "--data", d, "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    q.stdout.readline()
    q.send_signal(signal.SIGTERM)
    _, err = q.communicate(timeout=20)
    assert "decisions.jsonl:2" in err and "maybe" in err, err
    assert "not_in_this_dataset" in err and "1 sample id(s)" in err, err
    assert open(j).read() == text, "the journal is never rewritten"
    assert [x["seq"] for x in rows["decisions"]] == [1, 3], rows


def read_emb(path):
    """docs/formats.md "Embedding cache, version 1" -> (header dict, payload bytes)."""
    data = open(path, "rb").read()
    assert data[:8] == b"AFFEMB\0\n"
    pos = 8
    version, contract, w, h = struct.unpack_from("<IIII", data, pos)
    pos += 16

    def s():
        nonlocal pos
        (n,) = struct.unpack_from("<I", data, pos)
        pos += 4 + n
        return data[pos - n:pos].decode()

    s(), s()
    (count,) = struct.unpack_from("<I", data, pos)
    pos += 4
    tensors = []
    for _ in range(count):
        name = s()
        (rank,) = struct.unpack_from("<I", data, pos)
        pos += 4
        dims = list(struct.unpack_from("<%dq" % rank, data, pos))
        pos += 8 * rank
        tensors.append((name, dims))
    pos += 8  # payload hash
    return {"version": version, "contract": contract, "image": [w, h], "tensors": tensors}, data[pos:]


@case
def embedding_with_the_sam2_test_models_is_computed_once_and_cached():
    if not SAM_MODELS:
        print("     (skipped: no SAM test models; they need ONNX Runtime and python3-onnx)")
        return
    enc, dec = os.path.join(SAM_MODELS, "sam2_encoder.onnx"), os.path.join(SAM_MODELS, "sam2_decoder.onnx")
    cache = os.path.join(SCRATCH, "emb-cache")
    s = server("--sam", f"sam2:{enc},{dec}", "--cache", cache, data=DS)
    info = s.get_json("/api/info")
    assert info["sam"] == {"contract": "sam2", "decoder": "/api/model/decoder.onnx", "encoder": "sam2_encoder.onnx"}
    st, h, body = s.request("GET", "/api/embedding?id=mug_handle")
    assert st == 200 and h["content-type"] == "application/octet-stream", (st, body[:200])
    meta = json.loads(h["x-affordance-embedding"])
    assert meta["contract"] == "sam2" and meta["image"] == [640, 480], meta
    want = [("high_res_feats_0", [1, 32, 256, 256]), ("high_res_feats_1", [1, 64, 128, 128]),
            ("image_embed", [1, 256, 64, 64])]
    assert [(t["name"], t["shape"]) for t in meta["tensors"]] == [(n, sh) for n, sh in want], meta["tensors"]
    off = 0
    for t in meta["tensors"]:
        assert t["offset"] == off and t["bytes"] == 4 * int(np.prod(t["shape"])), t
        off += t["bytes"]
    assert len(body) == off, (len(body), off)
    files = [os.path.join(r, f) for r, _, fs in os.walk(cache) for f in fs if f.endswith(".emb")]
    assert len(files) == 1, files
    hdr, payload = read_emb(files[0])
    assert hdr["tensors"] == want and hdr["image"] == [640, 480] and payload == body, "served = cached bytes"
    # the encoder is a known function: image_embed = 16x16 average of the normalised channel k % 3, scaled
    emb = np.frombuffer(body[meta["tensors"][2]["offset"]:], np.float32).reshape(256, 64, 64)
    assert np.isfinite(emb).all() and emb.std() > 0, "not a constant"
    mtime = os.stat(files[0]).st_mtime_ns
    time.sleep(0.05)
    st, h2, body2 = s.request("GET", "/api/embedding?id=mug_handle")
    assert st == 200 and body2 == body and json.loads(h2["x-affordance-embedding"])["cached"] is True
    assert os.stat(files[0]).st_mtime_ns == mtime, "the second request did not recompute"
    assert json.loads(h["x-affordance-embedding"])["cached"] is False
    st, _, b = s.request("GET", "/api/model/decoder.onnx")
    assert st == 200 and b == open(dec, "rb").read()
    s.stop()
    # a new server finds the cache
    s = server("--sam", f"sam2:{enc},{dec}", "--cache", cache, data=DS)
    st, h3, _ = s.request("GET", "/api/embedding?id=mug_handle")
    assert st == 200 and json.loads(h3["x-affordance-embedding"])["cached"] is True
    assert os.stat(files[0]).st_mtime_ns == mtime
    s.stop()


@case
def export_runs_and_answers_its_report():
    d = fresh_dataset("ds-export")
    shutil.copy(PRED, os.path.join(d, "pred.jsonl"))
    s = server("--pred", os.path.join(d, "pred.jsonl"), data=d)
    for sid in ("mug_handle", "knife_handle"):
        assert s.post("/api/decisions", decision(sid, "accept"))[0] == 200
    assert s.post("/api/decisions", decision("hammer_handle", "reject"))[0] == 200
    st, j = s.post("/api/export", {"format": "coco"})
    assert st == 200, j
    out = os.path.join(d, "review", "export-coco")
    assert j == json.load(open(os.path.join(out, "export.json"))), "the answer is the export's report"
    inst = json.load(open(os.path.join(out, "instances.json")))
    assert all(a["iscrowd"] == 0 for a in inst["annotations"])
    kept = sorted(a["sample_id"] for a in inst["annotations"])
    assert kept == ["knife_handle", "mug_handle"], f"curated: the accepted samples only, got {kept}"
    # a decision made after the first export shows in the next one (the server's own journal state)
    assert s.post("/api/decisions", decision("knife_handle", "reject"))[0] == 200
    st, j = s.post("/api/export", {"format": "coco"})
    assert st == 200, j
    kept = [a["sample_id"] for a in json.load(open(os.path.join(out, "instances.json")))["annotations"]]
    assert kept == ["mug_handle"], kept
    # another folder is not overwritten unless asked
    other = os.path.join(SCRATCH, "export-png")
    assert s.post("/api/export", {"format": "png", "out": other})[0] == 200
    assert os.path.isfile(os.path.join(other, "masks", "mug_handle.png"))
    st, j = s.post("/api/export", {"format": "png", "out": other})
    assert st == 400, j
    assert s.post("/api/export", {"format": "png", "out": other, "overwrite": True})[0] == 200
    st, j = s.post("/api/export", {"format": "tiff"})
    assert st == 400 and j["error"]["field"] == "format"
    s.stop()


@case
def window_renders_frames_and_a_screenshot():
    xvfb = shutil.which("xvfb-run")
    if not xvfb:
        print("     (skipped: xvfb-run is missing: apt-get install xvfb)")
        return
    probe = run("review", "--help")
    if "--window" not in probe.stdout:
        raise AssertionError("review --help lists no --window")
    shot = os.path.join(SCRATCH, "window.png")
    sam = ["--sam", "sam2:%s,%s" % (os.path.join(SAM_MODELS, "sam2_encoder.onnx"),
                                     os.path.join(SAM_MODELS, "sam2_decoder.onnx"))] if SAM_MODELS else []
    p = subprocess.run([xvfb, "-a", "-s", "-screen 0 1400x1000x24", AFF, "review", "--data", DS, "--pred", PRED,
                        *sam, "--window", "--frames", "30", "--screenshot", shot], capture_output=True, text=True,
                       timeout=120)
    if p.returncode == 2 and "no window support" in p.stderr:
        print("     (skipped: this build has no window support: " + p.stderr.strip().splitlines()[-1] + ")")
        return
    assert p.returncode == 0, f"exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    m = re.search(r"^affordance review --window: (\d+) frames; state (\{.*\})$", p.stdout, re.M)
    assert m and int(m.group(1)) >= 30, p.stdout
    state = json.loads(m.group(2))
    assert state["ready"] and state["samples"] == len(SAMPLES) and state["error"] == "", state
    cur = state["current"]
    assert cur["id"] == SAMPLES[0]["id"] and state["view"]["texture_size"] == [640, 480], state["view"]
    assert state["view"]["texture_error"] == "" and cur["detail_error"] == "", state
    assert state["journal"]["last_seq"] == SRV.get_json("/api/decisions")["last_seq"], "the window read the journal"
    if SAM_MODELS:
        assert state["sam"]["available"] is True, state["sam"]
    data = open(shot, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    assert (w, h) == (1280, 800), (w, h)
    import zlib
    pos, idat = 8, b""
    while pos < len(data):
        n = struct.unpack(">I", data[pos:pos + 4])[0]
        if data[pos + 4:pos + 8] == b"IDAT":
            idat += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    ctype = data[25]
    bpp = {2: 3, 6: 4}[ctype]
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 1 + w * bpp)
    assert (raw[:, 0] == 0).all(), "the window writes unfiltered rows (stbi_write_force_png_filter = 0)"
    px = raw[:, 1:].reshape(h, w, bpp)[:, :, :3].reshape(-1, 3)
    colours = np.unique(px[::97], axis=0)
    assert len(colours) > 8, f"the screenshot has {len(colours)} colours: is anything drawn?"


for p in servers:
    if p.poll() is None:
        p.kill()
SRV.p.kill()
finish()
