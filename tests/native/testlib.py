"""The small harness the Python integration tests share: @case runs a test function at once, records
pass/fail (an AssertionError is a failure, with its message), and finish() prints the closing
"N passed, N failed" line and exits non-zero on any failure. Also the file helpers several suites share:
running the CLI, JSONL, and a grey PNG writer (zlib + struct only, so the expected bytes never come from
our own code)."""
import json
import struct
import subprocess
import sys
import zlib

results = {"passed": 0, "failed": 0}


def case(fn):
    try:
        fn()
        results["passed"] += 1
        print(f"ok   {fn.__name__}")
    except AssertionError as e:
        results["failed"] += 1
        print(f"FAIL {fn.__name__}: {e}")
    except Exception as e:  # an unexpected exception is a failure of that case, not a crash of the suite
        results["failed"] += 1
        print(f"FAIL {fn.__name__}: {type(e).__name__}: {e}")
    return fn


def finish():
    print(f"{results['passed']} passed, {results['failed']} failed")
    sys.exit(1 if results["failed"] else 0)


def runner(exe):
    """run(*args, check=None): the executable with args; check = the exit code it must return."""
    def run(*args, check=None):
        p = subprocess.run([exe, *args], capture_output=True, text=True)
        if check is not None:
            assert p.returncode == check, f"exit {p.returncode} (wanted {check}) for {args}\nstdout: {p.stdout}\nstderr: {p.stderr}"
        return p
    return run


def read_jsonl(path):
    with open(path) as f:
        return [json.loads(l) for l in f if l.strip()]


def png_chunk(t, d):
    return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)


def write_png(path, a):
    """An 8-bit grey PNG of the 2-D array `a` (values 0..255), filter 0 on every row."""
    import numpy as np
    a = np.asarray(a, np.uint8)
    h, w = a.shape
    raw = b"".join(b"\x00" + a[y].tobytes() for y in range(h))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
                + png_chunk(b"IDAT", zlib.compress(raw)) + png_chunk(b"IEND", b""))


def write_png_rgb(path, a):
    """An 8-bit RGB PNG of the H x W x 3 array `a`, filter 0 on every row."""
    import numpy as np
    a = np.asarray(a, np.uint8)
    h, w, _ = a.shape
    raw = b"".join(b"\x00" + a[y].tobytes() for y in range(h))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + png_chunk(b"IDAT", zlib.compress(raw)) + png_chunk(b"IEND", b""))
