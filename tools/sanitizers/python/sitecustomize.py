"""Loaded by every Debian python3 that a test of a sanitizer build starts (cmake/sanitizers.cmake puts
this folder on PYTHONPATH for ctest). python3 is not built with AddressSanitizer, so importing a module
that is (build/asan/python/affordance_reward*.so) fails unless the ASan runtime was loaded before
everything else. This re-executes the same interpreter, with the same arguments, with LD_PRELOAD naming
the runtime (AFF_ASAN_RUNTIME, e.g. gcc's libasan.so), and once that is done takes LD_PRELOAD out of the
environment again: the processes python starts in turn (our CLI links the runtime itself; node,
chromium, Xvfb, cmake do not want it) start as they would without this file. A python they start runs
through here again."""
import os
import sys

_runtime = os.environ.get("AFF_ASAN_RUNTIME", "")
if _runtime and os.path.exists(_runtime):
    if "AFF_ASAN_PRELOAD_BEFORE" not in os.environ:
        _env = dict(os.environ)
        _before = os.environ.get("LD_PRELOAD", "")
        _env["LD_PRELOAD"] = ":".join([_runtime] + ([_before] if _before else []))
        _env["AFF_ASAN_PRELOAD_BEFORE"] = _before  # what the children get back
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(sys.executable, [sys.executable] + sys.orig_argv[1:], _env)
    _before = os.environ.pop("AFF_ASAN_PRELOAD_BEFORE")
    if _before:
        os.environ["LD_PRELOAD"] = _before
    else:
        os.environ.pop("LD_PRELOAD", None)
