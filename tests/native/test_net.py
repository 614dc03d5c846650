"""Integration tests of `affordance infer / judge / engine / rewrite` against a REAL local HTTP server
process (openai_server.py: Python's ThreadingHTTPServer on 127.0.0.1, port 0) that speaks the OpenAI
chat-completions protocol with scripted answers and faults (500, 429 + Retry-After, timeouts, truncated
bodies, malformed JSON, dropped connections, slow bodies, 400).

Expected values come from the specs, computed here: the reference prompt text (affordance-r1.md
section 6, evaluation_aff_r1.py's QUESTION_TEMPLATE), the 840x840 squash (Pillow's BILINEAR, re-done
in numpy), the 840 -> original rule x' = int(x * W / 840 + 0.5) (section 2), Qwen2.5-VL's smart_resize.

usage: test_net.py BUILD_BIN_DIR SOURCE_DIR        (Debian's /usr/bin/python3 + python3-numpy)"""
import base64
import json
import math
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import traceback
import zlib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testlib  # noqa: E402
from testlib import finish  # noqa: E402


def case(fn):  # testlib's @case, with the time each case took and the failing line
    def where():
        try:
            fn()
        except AssertionError as e:
            tb = traceback.extract_tb(e.__traceback__)[-1]
            raise AssertionError(f"line {tb.lineno}: {tb.line}: {e}") from None
    where.__name__ = fn.__name__
    t = time.time()
    testlib.case(where)
    print(f"     {time.time() - t:.1f} s")
    return fn

AFF = os.path.join(sys.argv[1], "affordance")
SRC = os.path.abspath(sys.argv[2])
SAMPLE = os.path.join(SRC, "assets", "sample")
SERVER = os.path.join(SRC, "tests", "native", "openai_server.py")
TMP = tempfile.mkdtemp(prefix="aff_net_")
SAMPLES = [json.loads(l) for l in open(os.path.join(SAMPLE, "samples.jsonl")) if l.strip()]
BY_ID = {s["id"]: s for s in SAMPLES}

# ref: evaluation_aff_r1.py QUESTION_TEMPLATE (affordance-r1.md section 6: the training text has a comma
# after </think> and after </rethink>; evaluation does not), filled with the two-item example answer.
EVAL_TEMPLATE = (
    'Please answer "{Question}" with bboxs and points.'
    "Analyze the functional properties of specific parts of each object in the image and carefully find all "
    "the part(s) that matches the problem."
    "Output the thinking process in <think> </think>, rethinking process in <rethink> </rethink> and final "
    "answer in <answer> </answer> tags."
    "Output the bbox(es) and point(s) and affordance tpye(s) inside the interested object(s) in JSON format."
    "i.e., <think> thinking process here </think>"
    "<rethink> rethinking process here </rethink>"
    "<answer>{Answer}</answer>")
EXAMPLE_ANSWER = ('[{"bbox_2d": [10,100,200,210], "point_2d": [30,110], "affordance": "hold"}, '
                  '{"bbox_2d": [225,296,706,786], "point_2d": [302,410], "affordance": "grasp"}]')


def question(instr):  # evaluation: lower() then strip('."?!')
    return instr.lower().strip('."?!')


# ---- helpers ---------------------------------------------------------------------------------------

class Server:
    def __init__(self, script, name):
        self.script_path = os.path.join(TMP, name + ".script.json")
        self.log_path = os.path.join(TMP, name + ".log.jsonl")
        json.dump(script, open(self.script_path, "w"))
        if os.path.exists(self.log_path):
            os.remove(self.log_path)
        self.p = subprocess.Popen(["/usr/bin/python3", SERVER, "--script", self.script_path, "--log", self.log_path],
                                  stdout=subprocess.PIPE, text=True)
        line = self.p.stdout.readline()
        assert line.startswith("PORT "), f"server said {line!r}"
        self.port = int(line.split()[1])
        self.url = f"http://127.0.0.1:{self.port}/v1"

    def log(self):
        if not os.path.exists(self.log_path):
            return []
        return [json.loads(l) for l in open(self.log_path) if l.strip()]

    def __enter__(self):
        return self

    def __exit__(self, *a):
        self.p.terminate()
        self.p.wait(5)


def run(*args, check=None, env=None, timeout=120):
    p = subprocess.run([AFF, *args], capture_output=True, text=True, env=env, timeout=timeout)
    if check is not None:
        assert p.returncode == check, f"exit {p.returncode} (wanted {check}) for {args}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    return p


def read_jsonl(path):
    return [json.loads(l) for l in open(path) if l.strip()]


try:
    import io as _io

    from PIL import Image  # Debian's python3-pil: the reference's own resize
except ImportError:
    Image = None


def png_decode(data):
    if Image is not None:
        a = np.asarray(Image.open(_io.BytesIO(data)))
        return a if a.ndim == 3 else a[:, :, None]
    return png_decode_py(data)


def png_decode_py(data):
    """8-bit RGB / RGBA / grey PNG -> HxWxC uint8 (enough for stb's and our generator's files)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8, "8-bit PNGs only"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    c = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    stride = w * c
    out = np.zeros((h, stride), np.int32)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        cur = np.zeros(stride, np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:
            for x in range(stride):
                a = cur[x - c] if x >= c else 0
                b = prev[x]
                cc = prev[x - c] if x >= c else 0
                if f == 1:
                    v = a
                elif f == 3:
                    v = (a + b) // 2
                else:
                    p = a + b - cc
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - cc)
                    v = a if pa <= pb and pa <= pc else (b if pb <= pc else cc)
                cur[x] = (line[x] + v) & 255
        out[y] = cur
        prev = cur
    return out.reshape(h, w, c).astype(np.uint8)


def pil_bilinear_axis(src_len, dst_len):
    """Pillow's BILINEAR resampling weights along one axis (a triangle filter whose support grows with
    the reduction factor): a dst_len x src_len matrix."""
    scale = src_len / dst_len
    fs = max(scale, 1.0)
    m = np.zeros((dst_len, src_len))
    for i in range(dst_len):
        centre = (i + 0.5) * scale
        lo, hi = int(max(0, math.floor(centre - fs))), int(min(src_len, math.ceil(centre + fs)))
        for j in range(lo, hi):
            m[i, j] = max(0.0, 1.0 - abs((j + 0.5 - centre) / fs))
        m[i] /= m[i].sum()
    return m


def squash(img, w, h):
    if Image is not None:  # ref: evaluation_aff_r1.py image.resize((840, 840), PILImage.BILINEAR)
        return np.asarray(Image.fromarray(img).resize((w, h), Image.BILINEAR)).astype(np.float64)
    f = img.astype(np.float64)
    ax = pil_bilinear_axis(img.shape[1], w)
    ay = pil_bilinear_axis(img.shape[0], h)
    tmp = np.clip(np.rint(np.einsum("xj,yjc->yxc", ax, f)), 0, 255)  # horizontal pass, 8-bit intermediate
    return np.clip(np.rint(np.einsum("yi,ixc->yxc", ay, tmp)), 0, 255)


def smart_resize(h, w, factor=28, min_pixels=56 * 56, max_pixels=28 * 28 * 16384):
    # ref: qwen_vl_utils.smart_resize
    hb, wb = max(factor, round(h / factor) * factor), max(factor, round(w / factor) * factor)
    if hb * wb > max_pixels:
        beta = math.sqrt(h * w / max_pixels)
        hb, wb = math.floor(h / beta / factor) * factor, math.floor(w / beta / factor) * factor
    elif hb * wb < min_pixels:
        beta = math.sqrt(min_pixels / (h * w))
        hb, wb = math.ceil(h * beta / factor) * factor, math.ceil(w * beta / factor) * factor
    return hb, wb


def to_840(v, size):
    return int(round(v * 840 / size))


def to_original(v, size, space=840):  # ref: affordance-r1.md section 2
    return int(v * size / space + 0.5)


def answer_for(s):
    """A well-formed response whose box/point are the GT's, in the 840 space."""
    W, H = s["width"], s["height"]
    x1, y1, x2, y2 = s["gt"]["boxes"][0]
    px, py = s["gt"]["points"][0]
    b = [to_840(x1, W), to_840(y1, H), to_840(x2, W), to_840(y2, H)]
    p = [to_840(px, W), to_840(py, H)]
    return (f"<think>scripted for {s['id']}</think>\n<rethink>checked</rethink>\n<answer>"
            f'[{{"bbox_2d": {json.dumps(b)}, "point_2d": {json.dumps(p)}, "affordance": "{s["affordance"]}"}}]</answer>'), b, p


def marker(s):  # a piece of the rendered prompt unique to the sample
    return question(s["instruction"])


def normal_rules(answers_before=None):
    rules = []
    for s in SAMPLES:
        content = answer_for(s)[0]
        pre = (answers_before or {}).get(s["id"], [])
        rules.append({"match": marker(s), "answers": pre + [{"content": content}]})
    return rules


def subset(name, samples):
    """A dataset folder holding `samples` (lines of assets/sample), its images and masks linked."""
    data = os.path.join(TMP, name)
    shutil.rmtree(data, ignore_errors=True)
    os.makedirs(data)
    for d in ("images", "masks"):
        os.symlink(os.path.join(SAMPLE, d), os.path.join(data, d))
    with open(os.path.join(data, "samples.jsonl"), "w") as f:
        for s in samples:
            f.write(json.dumps(s) + "\n")
    return data


def user_parts(body):
    return [m for m in body["messages"] if m["role"] == "user"][0]["content"]


def body_sample(body):
    text = [p["text"] for p in user_parts(body) if p["type"] == "text"][0]
    for s in SAMPLES:
        if marker(s) in text:
            return s["id"]
    return None


# ---- infer -----------------------------------------------------------------------------------------

@case
def infer_sends_the_reference_prompt_and_the_squashed_image():
    with Server({"rules": normal_rules()}, "basic") as srv:
        out = os.path.join(TMP, "basic.jsonl")
        run("infer", "--data", SAMPLE, "--endpoint", srv.url, "--model", "aff-r1", "--out", out,
            "--concurrency", "4", check=0)
        log = srv.log()
    lines = read_jsonl(out)
    assert sorted(l["id"] for l in lines) == sorted(BY_ID), "one line per sample"
    for l in lines:
        assert l["coords"] == "model840" and l["prompt"] == "affordance-r1/eval@1" and l["resize"] == "squash840"
        assert l["model"] == "aff-r1" and l["timing"]["attempts"] == 1 and l["timing"]["ms"] >= 0
        assert l["usage"]["prompt_tokens"] == 1000 and "sample" not in l
        assert l["response"] == answer_for(BY_ID[l["id"]])[0]
    assert len(log) == len(SAMPLES), f"{len(log)} requests"
    checked_pixels = 0
    for rec in log:
        b = rec["body"]
        assert rec["path"] == "/v1/chat/completions"
        assert b["model"] == "aff-r1" and b["temperature"] == 0 and b["max_tokens"] == 1024
        assert b["messages"][0] == {"role": "system", "content": "You are a helpful assistant."}
        parts = user_parts(b)
        assert [p["type"] for p in parts] == ["image_url", "text"], "the image comes first, then the text"
        sid = body_sample(b)
        s = BY_ID[sid]
        want = EVAL_TEMPLATE.replace("{Question}", question(s["instruction"])).replace("{Answer}", EXAMPLE_ANSWER)
        assert parts[1]["text"] == want, f"{sid}: prompt text differs from the reference template"
        url = parts[0]["image_url"]["url"]
        assert url.startswith("data:image/png;base64,")
        sent = png_decode(base64.b64decode(url.split(",", 1)[1]))
        assert sent.shape == (840, 840, 3), f"{sid}: sent {sent.shape}"
        if sid in ("mug_handle", "cup_opening"):  # two images, checked pixel by pixel (numpy is slow here)
            orig = png_decode(open(os.path.join(SAMPLE, s["image"]), "rb").read())[:, :, :3]
            ref = squash(orig, 840, 840)
            diff = np.abs(ref - sent.astype(np.float64))
            assert diff.max() <= 3 and diff.mean() < 0.5, f"{sid}: squash differs (max {diff.max()}, mean {diff.mean():.3f})"
            checked_pixels += 1
    assert checked_pixels == 2


def jpeg_size(data):  # (width, height) from the SOF0/SOF2 segment of a baseline/progressive JPEG
    assert data[:2] == b"\xff\xd8", "not a JPEG (no SOI marker)"
    i = 2
    while i < len(data):
        assert data[i] == 0xFF, f"bad marker at {i}"
        m, n = data[i + 1], int.from_bytes(data[i + 2:i + 4], "big")
        if m in (0xC0, 0xC2):
            return int.from_bytes(data[i + 7:i + 9], "big"), int.from_bytes(data[i + 5:i + 7], "big")
        i += 2 + n
    raise AssertionError("no SOF segment")


@case
def infer_can_send_jpeg():
    picked = [BY_ID["mug_handle"], BY_ID["knife_blade"]]
    data = subset("jpeg_in", picked)
    with Server({"rules": normal_rules()}, "jpeg") as srv:
        out = os.path.join(TMP, "jpeg.jsonl")
        run("infer", "--data", data, "--endpoint", srv.url, "--model", "aff-r1", "--out", out,
            "--image-format", "jpeg", "--jpeg-quality", "85", check=0)
        log = srv.log()
    assert sorted(l["id"] for l in read_jsonl(out)) == sorted(s["id"] for s in picked)
    assert all(l["image_format"] == "jpeg" for l in read_jsonl(out))
    for rec in log:
        url = user_parts(rec["body"])[0]["image_url"]["url"]
        assert url.startswith("data:image/jpeg;base64,"), url[:40]
        assert jpeg_size(base64.b64decode(url.split(",", 1)[1])) == (840, 840)
    p = run("infer", "--data", data, "--endpoint", "http://127.0.0.1:9/v1", "--model", "m", "--out",
            os.path.join(TMP, "jpeg_bad.jsonl"), "--image-format", "webp", check=None)
    assert p.returncode != 0 and "--image-format" in p.stderr, p.stderr


@case
def answers_map_back_to_the_original_image():
    out = os.path.join(TMP, "basic.jsonl")  # from the case above
    seg = os.path.join(TMP, "basic_seg.jsonl")
    run("segment", "--data", SAMPLE, "--pred", out, "--segmenter", "grabcut", "--out", seg, "--threads", "2", check=0)
    for l in read_jsonl(seg):
        s = BY_ID[l["id"]]
        _, b, p = answer_for(s)
        W, H = s["width"], s["height"]
        want_b = [to_original(b[0], W), to_original(b[1], H), to_original(b[2], W), to_original(b[3], H)]
        want_p = [to_original(p[0], W), to_original(p[1], H)]
        assert l["items"][0]["bbox_2d"] == want_b, f"{l['id']}: {l['items'][0]['bbox_2d']} != {want_b}"
        assert l["items"][0]["point_2d"] == want_p
        # the GT box, through 840 and back, lands within a pixel of itself
        assert max(abs(a - g) for a, g in zip(want_b, s["gt"]["boxes"][0])) <= 1
    p = run("eval", "--data", SAMPLE, "--pred", seg, "--json", "-", check=0)
    assert json.loads(p.stdout)["missing"] == 0


@case
def every_fault_is_survived_retried_and_counted():
    faults = {
        "mug_handle": [{"status": 500, "body": "boom"}],
        "knife_handle": [{"status": 429, "retry_after": "2"}],
        "knife_blade": [{"content": "late", "delay": 6}],  # > --timeout 2.5: a client timeout
        "hammer_handle": [{"content": "cut", "fault": "truncate"}],
        "kettle_handle": [{"fault": "malformed"}],
        "kettle_spout": [{"fault": "drop"}],
        "scissors_handles": [{"fault": "nochoices"}],
        "cup_opening": [{"status": 503}, {"status": 502}],
        "bottle_cap": [{"status": 429, "retry_after": "date:+2"}],
    }
    slow = {"spoon_handle": 0.6}
    rules = normal_rules(faults)
    for r in rules:
        for sid, sec in slow.items():
            if r["match"] == marker(BY_ID[sid]):
                r["answers"][-1]["slow"] = sec
    out = os.path.join(TMP, "faults.jsonl")
    with Server({"rules": rules}, "faults") as srv:
        p = run("infer", "--data", SAMPLE, "--endpoint", srv.url, "--model", "m", "--out", out, "--concurrency", "8",
                "--timeout", "2.5", "--backoff", "0.05", "--retries", "3", check=0)
        log = srv.log()
    lines = read_jsonl(out)
    assert sorted(l["id"] for l in lines) == sorted(BY_ID), "every sample exactly once"
    by = {l["id"]: l for l in lines}
    # A dropped connection: libcurl itself reconnects once, silently, when a REUSED connection dies before
    # any byte of the answer (its own rule); on a fresh connection we see it and retry. Either way the
    # server sees the request twice and the sample is answered once.
    drop = by.pop("kettle_spout")
    dropped = faults.pop("kettle_spout")
    assert drop["response"] == answer_for(BY_ID["kettle_spout"])[0]
    assert drop["timing"]["attempts"] in (1, 2) and drop["timing"].get("retried", []) in ([], ["connection"])
    assert sum(body_sample(r["body"]) == "kettle_spout" for r in log) == 2
    for sid, pre in faults.items():
        assert by[sid]["timing"]["attempts"] == len(pre) + 1, f"{sid}: {by[sid]['timing']}"
        assert len(by[sid]["timing"]["retried"]) == len(pre)
        assert by[sid]["response"] == answer_for(BY_ID[sid])[0]
    assert by["mug_handle"]["timing"]["retried"] == ["500"]
    assert by["knife_blade"]["timing"]["retried"] == ["timeout"]
    assert by["hammer_handle"]["timing"]["retried"] == ["truncated"]
    assert by["kettle_handle"]["timing"]["retried"] == ["bad_body"]
    assert by["cup_opening"]["timing"]["retried"] == ["503", "502"]
    # Retry-After honoured: 2 s, and an HTTP date 2 s ahead (whole seconds: at least 1 s)
    assert by["knife_handle"]["timing"]["ms"] >= 2000, by["knife_handle"]["timing"]
    assert by["knife_handle"]["timing"]["retried"][0].startswith("429 retry-after 2")
    assert by["bottle_cap"]["timing"]["ms"] >= 1000, by["bottle_cap"]["timing"]
    slow_t = by["spoon_handle"]["timing"]  # a body trickled over 0.6 s is slow, not a fault
    assert slow_t["attempts"] == 1 and slow_t["ms"] >= 450, slow_t  # 4 of the 5 pauses precede the last byte
    n_retries = sum(len(v) for v in faults.values()) + drop["timing"]["attempts"] - 1
    assert len(log) == len(SAMPLES) + sum(len(v) for v in faults.values()) + len(dropped), f"{len(log)} requests"
    assert f"{n_retries} retries" in p.stderr, p.stderr
    for k in ("timeout 1", "truncated 1", "bad_body 2", "429 2", "5xx 3"):
        assert k in p.stderr, f"'{k}' not in the summary: {p.stderr}"


@case
def a_request_that_keeps_failing_writes_nothing_and_a_rerun_retries_it():
    rules = normal_rules({"mug_handle": [{"status": 500}] * 10, "cup_opening": [{"status": 400, "body": "bad"}] * 10})
    out = os.path.join(TMP, "giveup.jsonl")
    with Server({"rules": rules}, "giveup") as srv:
        p = run("infer", "--data", SAMPLE, "--endpoint", srv.url, "--model", "m", "--out", out, "--retries", "2",
                "--backoff", "0.01", check=1)
        log = srv.log()
    ids = [l["id"] for l in read_jsonl(out)]
    assert "mug_handle" not in ids and "cup_opening" not in ids and len(ids) == len(SAMPLES) - 2
    assert sum(body_sample(r["body"]) == "mug_handle" for r in log) == 3, "1 + --retries 2 attempts"
    assert sum(body_sample(r["body"]) == "cup_opening" for r in log) == 1, "a 400 is not retried"
    assert "mug_handle" in p.stderr and "HTTP 400" in p.stderr and "rerun" in p.stderr
    with Server({"rules": normal_rules()}, "giveup2") as srv:
        run("infer", "--data", SAMPLE, "--endpoint", srv.url, "--model", "m", "--out", out, check=0)
        log = srv.log()
    assert sorted(body_sample(r["body"]) for r in log) == ["cup_opening", "mug_handle"], "only the two are asked again"
    assert sorted(l["id"] for l in read_jsonl(out)) == sorted(BY_ID)


@case
def killed_mid_run_then_rerun_gives_every_sample_exactly_once():
    rules = normal_rules()
    for r in rules:
        r["answers"][-1]["delay"] = 0.4
    out = os.path.join(TMP, "killed.jsonl")
    with Server({"rules": rules}, "killed") as srv:
        proc = subprocess.Popen([AFF, "infer", "--data", SAMPLE, "--endpoint", srv.url, "--model", "m", "--out", out,
                                 "--concurrency", "2"], stderr=subprocess.DEVNULL)
        t0 = time.time()
        while time.time() - t0 < 30:
            if os.path.exists(out) and len(open(out).read().splitlines()) >= 4:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    n_before = len(read_jsonl(out))
    assert 4 <= n_before < len(SAMPLES), f"{n_before} lines before the kill"
    with open(out, "a") as f:  # what a kill during write() leaves: a torn line
        f.write('{"id": "knife_blade", "response": "<think> half')
    with Server({"rules": normal_rules()}, "killed2") as srv:
        p = run("infer", "--data", SAMPLE, "--endpoint", srv.url, "--model", "m", "--out", out, check=0)
        log = srv.log()
    lines = read_jsonl(out)  # every line parses: the torn tail is gone
    ids = [l["id"] for l in lines]
    assert sorted(ids) == sorted(BY_ID), f"duplicates or losses: {sorted(ids)}"
    assert len(log) == len(SAMPLES) - n_before, "the rerun asks only for what was missing"
    assert "torn" in p.stderr and "resuming" in p.stderr


@case
def a_rerun_with_another_model_is_refused():
    out = os.path.join(TMP, "basic.jsonl")
    p = run("infer", "--data", SAMPLE, "--endpoint", "http://127.0.0.1:9/v1", "--model", "other", "--out", out, check=2)
    assert "another run" in p.stderr and "'aff-r1'" in p.stderr


@case
def samples_k_and_temperature():
    out = os.path.join(TMP, "k3.jsonl")
    data = subset("two", SAMPLES[:2])
    with Server({"rules": normal_rules()}, "k3") as srv:
        run("infer", "--data", data, "--endpoint", srv.url, "--model", "m", "--out", out, "--samples", "3",
            "--temperature", "0.8", "--seed", "5", check=0)
        log = srv.log()
    lines = read_jsonl(out)
    assert sorted((l["id"], l["sample"]) for l in lines) == sorted((s["id"], k) for s in SAMPLES[:2] for k in range(3))
    assert all(r["body"]["temperature"] == 0.8 for r in log)
    assert sorted(r["body"]["seed"] for r in log) == [5, 5, 6, 6, 7, 7]


@case
def smart_resize_sends_the_qwen_size_and_maps_items_back():
    out = os.path.join(TMP, "smart.jsonl")
    s = BY_ID["kettle_spout"]  # 1280 x 720
    hb, wb = smart_resize(s["height"], s["width"])
    content = ('<think>t</think><rethink>r</rethink><answer>[{"bbox_2d": [100, 200, 300, 400], '
               '"point_2d": [150, 250], "affordance": "pour"}]</answer>')
    data = subset("one", [s])
    with Server({"default": {"content": content}}, "smart") as srv:
        run("infer", "--data", data, "--endpoint", srv.url, "--model", "m", "--out", out, "--resize", "smart", check=0)
        log = srv.log()
    url = user_parts(log[0]["body"])[0]["image_url"]["url"]
    sent = png_decode(base64.b64decode(url.split(",", 1)[1]))
    assert sent.shape[:2] == (hb, wb), f"sent {sent.shape[:2]}, smart_resize says {(hb, wb)}"
    l = read_jsonl(out)[0]
    assert l["resize"] == "smart" and l["answer_space"] == f"model{wb}x{hb}" and l["items_coords"] == "original"
    W, H = s["width"], s["height"]
    assert l["items"][0]["bbox_2d"] == [to_original(100, W, wb), to_original(200, H, hb), to_original(300, W, wb),
                                        to_original(400, H, hb)]
    assert l["items"][0]["point_2d"] == [to_original(150, W, wb), to_original(250, H, hb)]


@case
def api_key_is_sent_and_never_printed():
    key = "sk-test-5d41402abc4b2a76b9719d911017c592"
    env = dict(os.environ, MY_KEY=key)
    rules = normal_rules({"mug_handle": [{"status": 401, "body": "invalid key " + key}] * 3})
    out = os.path.join(TMP, "key.jsonl")
    with Server({"rules": rules}, "key") as srv:
        p = run("infer", "--data", SAMPLE, "--endpoint", srv.url, "--model", "m", "--out", out, "--api-key-env",
                "MY_KEY", "--progress", env=env, check=1)
        log = srv.log()
    assert all(r["auth"] == "Bearer " + key for r in log)
    assert key not in p.stderr and key not in p.stdout, "the key leaked into the output"
    assert "[redacted]" in p.stderr and "HTTP 401" in p.stderr
    assert "infer: 15/15" in p.stderr or "infer: 14/15" in p.stderr, "the --progress line"
    with Server({"rules": normal_rules()}, "nokey") as srv:
        run("infer", "--data", SAMPLE, "--endpoint", srv.url, "--model", "m", "--out", os.path.join(TMP, "nokey.jsonl"),
            "--api-key-env", "AFF_NO_SUCH_VAR", check=0)
        assert all(r["auth"] is None for r in srv.log())


@case
def no_endpoint_no_recorded_is_a_clear_error_and_recorded_replays():
    p = run("infer", "--data", SAMPLE, "--out", os.path.join(TMP, "none.jsonl"), check=2)
    assert "--endpoint" in p.stderr and "--recorded" in p.stderr
    out = os.path.join(TMP, "rec.jsonl")
    rec = os.path.join(SAMPLE, "predictions.jsonl")
    p = run("infer", "--data", SAMPLE, "--recorded", rec, "--out", out, check=0)
    assert "replaying the recorded responses" in p.stderr and "spoon_handle" in p.stderr
    recorded = {l["id"]: l for l in read_jsonl(rec)}
    lines = read_jsonl(out)
    assert sorted(l["id"] for l in lines) == sorted(recorded)
    assert all(l["source"] == "recorded" and l["response"] == recorded[l["id"]]["response"] for l in lines)
    p = run("infer", "--data", SAMPLE, "--recorded", rec, "--out", out, check=0)
    assert len(read_jsonl(out)) == len(recorded), "a rerun adds nothing"


# ---- judge -----------------------------------------------------------------------------------------

def segmented_recorded():  # the segmented answers of answers_map_back_to_the_original_image
    return os.path.join(TMP, "basic_seg.jsonl")


@case
def judge_with_the_scripted_vlm():
    seg = segmented_recorded()
    segl = {l["id"]: l for l in read_jsonl(seg)}
    verdicts = {"mug_handle": '{"verdict": "accept", "score": 9, "reason": "the handle"}',
                "knife_handle": '{"verdict": "reject", "score": 2, "reason": "wrong part"}',
                "knife_blade": "I think it is fine",  # not a verdict: a person decides
                "hammer_handle": '```json\n{"verdict": "accept", "score": 5, "reason": "meh"}\n```'}
    rules = [{"match": BY_ID[i]["instruction"], "answers": [{"status": 500}, {"content": v}] if i == "mug_handle"
              else [{"content": v}]} for i, v in verdicts.items()]
    out = os.path.join(TMP, "judge_vlm.jsonl")
    with Server({"rules": rules, "default": {"content": '{"verdict": "unsure", "score": 5, "reason": "?"}'}},
                "judge") as srv:
        run("judge", "--data", SAMPLE, "--pred", seg, "--endpoint", srv.url, "--model", "judge-4o", "--out", out,
            "--backoff", "0.01", check=0)
        log = srv.log()
    by = {l["id"]: l["judge"] for l in read_jsonl(out)}
    assert sorted(by) == sorted(segl)
    assert by["mug_handle"]["decision"] == "accept" and by["mug_handle"]["score"] == 9
    assert by["knife_handle"]["decision"] == "reject"
    assert by["knife_blade"]["decision"] == "human" and "not a verdict" in by["knife_blade"]["reason"]
    assert by["hammer_handle"]["decision"] == "human", "accept with score 5 < 7 goes to a person"
    assert all(j["judge"] == "judge-4o" and j["prompt"] == "judge-vlm@1" for j in by.values())
    # the request: the instruction in the text, the overlay at the original size, tinted where the mask is
    rec = [r for r in log if BY_ID["mug_handle"]["instruction"] in json.dumps(r["body"])][-1]
    parts = user_parts(rec["body"])
    assert BY_ID["mug_handle"]["instruction"] in [p for p in parts if p["type"] == "text"][0]["text"]
    ov = png_decode(base64.b64decode(parts[0]["image_url"]["url"].split(",", 1)[1]))[:, :, :3].astype(int)
    s = BY_ID["mug_handle"]
    orig = png_decode(open(os.path.join(SAMPLE, s["image"]), "rb").read())[:, :, :3].astype(int)
    assert ov.shape == orig.shape, f"overlay {ov.shape} vs image {orig.shape}"
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import coco_ref
    m = coco_ref.obj_to_mask(segl["mug_handle"]["masks"][0]).astype(bool)
    inside = np.abs(ov[m] - orig[m]).mean()
    far = ~m
    far[:, :] = far
    assert inside > 20, f"the mask is not drawn over the image (mean change {inside:.1f})"
    # pixels away from the mask, its contour, boxes and points are untouched
    ys, xs = np.nonzero(m)
    corner = (slice(0, 5), slice(0, 5))
    assert np.array_equal(ov[corner], orig[corner])


@case
def judge_without_endpoint_is_the_named_geometric_judge():
    seg = segmented_recorded()
    out = os.path.join(TMP, "judge_geo.jsonl")
    p = run("judge", "--data", SAMPLE, "--pred", seg, "--out", out, check=0)
    assert "geometric" in p.stderr
    lines = read_jsonl(out)
    assert len(lines) == len(read_jsonl(seg))
    for l in lines:
        j = l["judge"]
        assert j["judge"] == "geometric@1" and j["prompt"] is None and "geometric" in j["reason"]
        assert j["decision"] in ("accept", "reject", "human") and len(j["checks"]) == 5
        want = ("accept" if j["verdict"] == "accept" and j["score"] >= 7 else
                "reject" if j["verdict"] == "reject" or j["score"] <= 3 else "human")
        assert j["decision"] == want, f"{l['id']}: policy gave {j['decision']} for {j['verdict']}/{j['score']}"
    p = run("judge", "--data", SAMPLE, "--pred", os.path.join(TMP, "rec.jsonl"), "--out", os.path.join(TMP, "j2.jsonl"),
            check=1)
    assert "segment" in p.stderr, "unsegmented predictions are refused with what to do"


# ---- engine ----------------------------------------------------------------------------------------

@case
def engine_loop_on_the_sample_with_recorded_responses_and_the_geometric_judge():
    work = os.path.join(TMP, "engine")
    cfg = os.path.join(TMP, "engine.json")
    json.dump({"format": "affordance-studio/engine", "version": 1, "work_dir": "engine",
               "infer": {"recorded": os.path.join(SAMPLE, "predictions.jsonl")},
               "segment": {"segmenter": "grabcut", "threads": 2}, "reward": {"profile": "reference"},
               "judge": {"policy": "accept=7,reject=3"}}, open(cfg, "w"))
    p = run("engine", "--data", SAMPLE, "--config", cfg, check=0)
    summ = json.load(open(os.path.join(work, "summary.json")))
    steps = {s["step"]: s for s in summ["steps"]}
    assert list(steps) == ["infer", "segment", "eval", "reward", "judge", "queue"]
    assert all(s["status"] == "ran" for s in steps.values()), steps
    queue = read_jsonl(os.path.join(work, "queue.jsonl"))
    assert len(queue) == 14
    for l in queue:
        assert "masks" in l and l["judge"]["judge"] == "geometric@1" and "reward" in l and "iou" in l
    j = summ["judge"]
    assert j["accept"] + j["reject"] + j["human"] == 14
    assert sum(l["judge"]["decision"] == "accept" for l in queue) == j["accept"]
    ev = json.loads(run("eval", "--data", SAMPLE, "--pred", os.path.join(work, "segmented.jsonl"), "--json", "-",
                        check=0).stdout)
    assert summ["metrics"]["gIoU"] == ev["gIoU"] and summ["metrics"]["missing"] == 1
    assert "gIoU" in p.stdout and "accept" in p.stdout and "review --data" in p.stdout
    # resumable: a rerun finds every checkpoint and rewrites the same queue
    before = open(os.path.join(work, "queue.jsonl")).read()
    p = run("engine", "--data", SAMPLE, "--config", cfg, check=0)
    steps = {s["step"]: s for s in json.load(open(os.path.join(work, "summary.json")))["steps"]}
    assert steps["infer"]["status"] == "done before" and steps["segment"]["status"] == "done before"
    assert steps["judge"]["status"] == "done before"
    assert open(os.path.join(work, "queue.jsonl")).read() == before
    # a judge killed half-way: its checkpoint loses the last lines; the rerun judges only those
    jl = open(os.path.join(work, "judge.jsonl")).read().splitlines(True)
    open(os.path.join(work, "judge.jsonl"), "w").write("".join(jl[:9]) + jl[9][:20])
    p = run("engine", "--data", SAMPLE, "--config", cfg, check=0)
    assert "resuming: 9 judged" in p.stderr, p.stderr
    assert open(os.path.join(work, "queue.jsonl")).read() == before


@case
def engine_config_errors_name_the_file_and_key():
    cfg = os.path.join(TMP, "bad_engine.json")
    json.dump({"format": "affordance-studio/engine", "infr": {}}, open(cfg, "w"))
    p = run("engine", "--data", SAMPLE, "--config", cfg, check=2)
    assert "bad_engine.json" in p.stderr and "infr" in p.stderr


# ---- rewrite ---------------------------------------------------------------------------------------

@case
def rewrite_keeps_the_original_and_rejects_leaks():
    picked = [BY_ID[i] for i in ("mug_handle", "knife_blade", "chair_seat")]
    data = subset("rw_in", [dict(s, hoi=s["image"]) for s in picked])
    rules = [
        {"match": 'Direct instruction: "' + picked[0]["instruction"],
         "answers": [{"content": '{"instruction": "Grab the mug by its Handle."}'},
                     {"content": '{"instruction": "My coffee is hot; how do I lift this without burning myself?"}'}]},
        {"match": 'Direct instruction: "' + picked[1]["instruction"],
         "answers": [{"content": '{"instruction": "I need to slice these tomatoes thinly."}'}]},
        {"match": 'Direct instruction: "' + picked[2]["instruction"],
         "answers": [{"content": '{"instruction": "Sit on the chairs seat."}'}]},
    ]
    out = os.path.join(TMP, "rw_out")
    shutil.rmtree(out, ignore_errors=True)
    with Server({"rules": rules}, "rewrite") as srv:
        p = run("rewrite", "--data", data, "--endpoint", srv.url, "--model", "gpt-4o", "--out", out,
                "--hoi-image", "hoi", "--leak-retries", "1", check=0)
        log = srv.log()
    rows = {r["id"]: r for r in read_jsonl(os.path.join(out, "samples.jsonl"))}
    assert list(rows) == [s["id"] for s in picked], "dataset order"
    mug = rows["mug_handle"]
    assert mug["original_instruction"] == picked[0]["instruction"]
    assert mug["instruction"] == "My coffee is hot; how do I lift this without burning myself?"
    assert mug["rewrite"]["attempts"] == 2 and "handle" in mug["rewrite"]["rejected"][0]["why"]
    assert rows["knife_blade"]["instruction"] == "I need to slice these tomatoes thinly."
    chair = rows["chair_seat"]
    assert chair["rewrite"]["status"] == "leaked" and chair["instruction"] == picked[2]["instruction"]
    assert len(chair["rewrite"]["rejected"]) == 2
    assert all(r["hoi"] == BY_ID[i]["image"] for i, r in rows.items()), "other fields kept"
    assert len(log) == 5
    assert all(len([p for p in user_parts(r["body"]) if p["type"] == "image_url"]) == 2 for r in log), "image + HOI"
    assert os.path.exists(os.path.join(out, "images", "mug.png"))
    run("validate", "--data", out, check=0)
    # a rerun: every sample is done, nothing is asked
    with Server({"rules": rules}, "rewrite2") as srv:
        run("rewrite", "--data", data, "--endpoint", srv.url, "--model", "gpt-4o", "--out", out, check=0)
        assert srv.log() == []


finish()
