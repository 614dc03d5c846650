"""Loaded by every Debian python3 that a test of a sanitizer build starts (cmake/sanitizers.cmake puts
this folder on PYTHONPATH for ctest). python3 is not built with AddressSanitizer, so importing a module
that is (build/asan/python/affordance_reward*.so) fails unless the ASan runtime was loaded before
everything else. This re-executes the same interpreter, with the same arguments, with LD_PRELOAD naming
the runtime (AFF_ASAN_RUNTIME, e.g. gcc's libasan.so), and once that is done takes LD_PRELOAD out of the
environment again: the processes python starts in turn (our CLI links the runtime itself; node,
chromium, Xvfb, cmake do not want it) start as they would without this file. A python they start runs
through here again.

LeakSanitizer is off in the python process itself (detect_leaks=0 there, the caller's ASAN_OPTIONS given
back to its children): CPython and numpy leave objects unfreed at exit by design, and their frames carry
no frame pointers or symbols, so no suppression could tell those leaks from one of our module's without
also hiding ours. AddressSanitizer and UBSan stay on in it; our CLI, which python starts, keeps the leak
check, and the engine code the module wraps is leak-checked by the engine tests."""
import os
import sys

_runtime = os.environ.get("AFF_ASAN_RUNTIME", "")
if _runtime and os.path.exists(_runtime):
    if "AFF_ASAN_PRELOAD_BEFORE" not in os.environ:
        _env = dict(os.environ)
        _before = os.environ.get("LD_PRELOAD", "")
        # libstdc++ too: python does not link it, and ASan, set up before it is loaded, would find no
        # __cxa_throw to forward to (a CHECK failure at the module's first C++ throw).
        _env["LD_PRELOAD"] = ":".join([_runtime, "libstdc++.so.6"] + ([_before] if _before else []))
        _env["AFF_ASAN_PRELOAD_BEFORE"] = _before  # what the children get back
        _env["AFF_ASAN_OPTIONS_BEFORE"] = os.environ.get("ASAN_OPTIONS", "")
        _env["ASAN_OPTIONS"] = ":".join(x for x in (os.environ.get("ASAN_OPTIONS", ""), "detect_leaks=0") if x)
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(sys.executable, [sys.executable] + sys.orig_argv[1:], _env)
    # Preloaded: give the children the caller's LD_PRELOAD and ASAN_OPTIONS back.
    for _name, _saved in (("LD_PRELOAD", "AFF_ASAN_PRELOAD_BEFORE"), ("ASAN_OPTIONS", "AFF_ASAN_OPTIONS_BEFORE")):
        _before = os.environ.pop(_saved, "")
        if _before:
            os.environ[_name] = _before
        else:
            os.environ.pop(_name, None)
