#!/usr/bin/python3
"""Throughput of the network client against tests/native/openai_server.py in its no-delay mode
(every request answered at once with a fixed chat completion, no request log):

  1. bench_net: the HTTP client alone, N fixed ~2 KB chat bodies, 64 in flight;
  2. `affordance infer` end to end at --concurrency 64 on N samples of one 64x64 image (prepared once: the client caches prepared images by path, so this measures the request path, not image preparation) (each request:
     read + decode the image, squash it to 840x840, PNG-encode, base64, render the prompt, send, parse,
     append + fsync a line).

Client CPU is the client process's user + system time (os.wait4's rusage); the server's is printed
beside it, since Python's server is usually the bottleneck.

usage: bench_net.py BUILD_BIN_DIR [N=2000]"""
import json
import os
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

BIN = sys.argv[1]
N = int(sys.argv[2]) if len(sys.argv) > 2 else 2000
HERE = os.path.dirname(os.path.abspath(__file__))
SERVER = os.path.join(HERE, "..", "tests", "native", "openai_server.py")
TMP = tempfile.mkdtemp(prefix="bench_net_")
ANSWER = ('<think>t</think><rethink>r</rethink><answer>[{"bbox_2d": [100,100,300,300], '
          '"point_2d": [200,200], "affordance": "hold"}]</answer>')


def start_server():
    script = os.path.join(TMP, "script.json")
    json.dump({"default": {"content": ANSWER}}, open(script, "w"))
    p = subprocess.Popen(["/usr/bin/python3", SERVER, "--script", script, "--no-log"], stdout=subprocess.PIPE, text=True)
    port = int(p.stdout.readline().split()[1])
    return p, f"http://127.0.0.1:{port}/v1"


def proc_cpu(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    tck = os.sysconf("SC_CLK_TCK")
    return (int(fields[11]) + int(fields[12])) / tck


def timed(cmd):
    t = time.time()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, status, ru = os.wait4(p.pid, 0)
    out, err = p.stdout.read(), p.stderr.read()
    return time.time() - t, ru.ru_utime + ru.ru_stime, out, err, os.waitstatus_to_exitcode(status)


def png(path, w, h):
    raw = b"".join(b"\x00" + bytes(v for x in range(w) for v in (x * 4 % 256, y * 4 % 256, 128)) for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                           + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def main():
    srv, url = start_server()
    try:
        s0 = proc_cpu(srv.pid)
        wall, cpu, out, err, rc = timed([os.path.join(BIN, "bench_net"), url, str(N), "64"])
        s1 = proc_cpu(srv.pid)
        r = json.loads(out)
        print(f"bench_net (client alone): {N} requests, 64 in flight: {r['req_per_s']:.0f} req/s, client CPU "
              f"{cpu:.2f} s ({1e6 * cpu / N:.0f} us/request), server CPU {s1 - s0:.2f} s, exit {rc}")
        data = os.path.join(TMP, "data")
        os.makedirs(os.path.join(data, "images"))
        png(os.path.join(data, "images", "a.png"), 64, 64)
        with open(os.path.join(data, "samples.jsonl"), "w") as f:
            for i in range(N):
                f.write(json.dumps({"id": f"s{i}", "image": "images/a.png", "width": 64, "height": 64,
                                    "instruction": f"where do I hold it {i}?"}) + "\n")
        outp = os.path.join(TMP, "pred.jsonl")
        s0 = proc_cpu(srv.pid)
        wall, cpu, out, err, rc = timed([os.path.join(BIN, "affordance"), "infer", "--data", data, "--endpoint", url,
                                         "--model", "bench", "--out", outp, "--concurrency", "64", "--quiet"])
        s1 = proc_cpu(srv.pid)
        print(f"affordance infer (end to end): {N} samples, --concurrency 64: {N / wall:.0f} samples/s, client CPU "
              f"{cpu:.2f} s ({1e6 * cpu / N:.0f} us/sample), server CPU {s1 - s0:.2f} s, exit {rc}")
        print("  " + err.strip().splitlines()[-1])
    finally:
        srv.terminate()
        srv.wait()
        shutil.rmtree(TMP, ignore_errors=True)


if __name__ == "__main__":
    main()
