"""native/io/npy.h against numpy itself: npy_probe writes float32 / int64 arrays (values from closed
formulas repeated here), numpy.load must read the same shape, dtype and bits; numpy-written files must
read back through npy_read; bad paths and bad files give errors naming the file."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from testlib import case, finish  # noqa: E402

PROBE = sys.argv[1]
TMP = tempfile.mkdtemp(prefix="aff_npy_")


def f32_bits(n):
    i = np.arange(n, dtype=np.uint64)
    return ((i * np.uint64(2654435761) + np.uint64(12345)) & np.uint64(0xFFFFFFFF)).astype(np.uint32)


def i64_values(n):
    i = np.arange(n, dtype=np.uint64)
    with np.errstate(over="ignore"):
        return (i * np.uint64(0x9E3779B97F4A7C15)).view(np.int64)


def probe(*args):
    return subprocess.run([PROBE, *args], capture_output=True, text=True)


p = probe("write", TMP)
assert p.returncode == 0, p.stderr

SHAPES = {"f32_2d": (7, 13), "f32_1d": (5,), "f32_0d": (), "f32_3d": (2, 3, 4), "f32_empty": (0, 4),
          "f32_wide": (3, 70000)}


@case
def float32_arrays_load_bit_exact():
    for name, shape in SHAPES.items():
        a = np.load(os.path.join(TMP, name + ".npy"))
        assert a.dtype == np.float32 and a.shape == shape, (name, a.dtype, a.shape)
        assert not np.isfortran(a) or a.ndim < 2
        want = f32_bits(int(np.prod(shape, dtype=np.int64))).reshape(shape)
        assert np.array_equal(a.view(np.uint32), want), name


@case
def int64_arrays_load_exact():
    a = np.load(os.path.join(TMP, "i64_2d.npy"))
    want = i64_values(30).copy()
    want[0] = np.iinfo(np.int64).min
    want[1] = np.iinfo(np.int64).max
    assert a.dtype == np.int64 and a.shape == (6, 5)
    assert np.array_equal(a, want.reshape(6, 5))
    b = np.load(os.path.join(TMP, "i64_1d.npy"))
    assert b.dtype == np.int64 and b.tolist() == [1, 60, 60]


@case
def header_is_64_byte_aligned_version_1():
    for name in list(SHAPES) + ["i64_2d", "i64_1d"]:
        with open(os.path.join(TMP, name + ".npy"), "rb") as f:
            raw = f.read()
        assert raw[:8] == b"\x93NUMPY\x01\x00", name
        hlen = raw[8] | raw[9] << 8
        assert (10 + hlen) % 64 == 0 and raw[10 + hlen - 1:10 + hlen] == b"\n", name
        with open(os.path.join(TMP, name + ".npy"), "rb") as f:
            assert np.lib.format.read_magic(f) == (1, 0)
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
            assert fortran is False


@case
def numpy_written_files_read_back():
    cases = {
        "np_f32.npy": np.frombuffer(f32_bits(24).tobytes(), np.float32).reshape(2, 3, 4),
        "np_i64.npy": i64_values(10).reshape(10),
        "np_f32_0d.npy": np.float32(-0.0).reshape(()),
    }
    for name, arr in cases.items():
        path = os.path.join(TMP, name)
        np.save(path, arr)
        p = probe("read", path)
        assert p.returncode == 0, p.stderr
        got = json.loads(p.stdout)
        assert got["descr"] == arr.dtype.str and got["shape"] == list(arr.shape), got
        bits = arr.view(np.uint32) if arr.dtype == np.float32 else arr
        assert got["bits"] == bits.reshape(-1).tolist(), name
    # Our own files read back through npy_read too.
    p = probe("read", os.path.join(TMP, "f32_2d.npy"))
    assert json.loads(p.stdout)["bits"] == f32_bits(91).tolist()


@case
def bad_files_are_named():
    p = probe("bad", os.path.join(TMP, "no_such_dir", "x.npy"))
    assert p.returncode == 1 and "no_such_dir" in p.stdout and "cannot create" in p.stdout, p.stdout
    junk = os.path.join(TMP, "junk.npy")
    with open(junk, "wb") as f:
        f.write(b"not an npy file at all")
    p = probe("read", junk)
    assert p.returncode == 1 and "junk.npy" in p.stderr and "magic" in p.stderr, p.stderr
    short = os.path.join(TMP, "short.npy")
    with open(os.path.join(TMP, "f32_2d.npy"), "rb") as f:
        raw = f.read()
    with open(short, "wb") as f:
        f.write(raw[:-4])
    p = probe("read", short)
    assert p.returncode == 1 and "short.npy" in p.stderr and "bytes" in p.stderr, p.stderr
    fortran = os.path.join(TMP, "fortran.npy")
    np.save(fortran, np.asfortranarray(np.zeros((3, 2), np.float32)))
    p = probe("read", fortran)
    assert p.returncode == 1 and "Fortran" in p.stderr, p.stderr
    # A failed write leaves a previous good file untouched.
    good = os.path.join(TMP, "f32_1d.npy")
    before = open(good, "rb").read()
    os.chmod(TMP, 0o500)
    try:
        if os.geteuid() != 0:  # root ignores directory permissions
            p = probe("bad", good)
            assert p.returncode == 1
    finally:
        os.chmod(TMP, 0o700)
    assert open(good, "rb").read() == before


finish()
