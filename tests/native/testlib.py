"""The small harness the Python integration tests share: @case runs a test function at once, records
pass/fail (an AssertionError is a failure, with its message), and finish() prints the closing
"N passed, N failed" line and exits non-zero on any failure."""
import sys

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
