"""Wall time of ``shakerdeck validate --quick`` (all seven cases), per case. Target: the whole quick suite within
60 s on one core of a CI machine, so that it stays a routine check (it used to be a timed unit test)."""

from __future__ import annotations

import time

TARGET_S = 60.0


def main() -> int:
    """Print each case's seconds and the total against the target."""
    from shakerdeck.validation.suite import CASES, run_suite

    run_suite(quick=True, cases=[1])  # numba compile / cache load, not timed
    total = 0.0
    for case, (title, _) in CASES.items():
        t0 = time.perf_counter()
        report = run_suite(quick=True, cases=[case])
        dt = time.perf_counter() - t0
        total += dt
        print(f"case {case} ({title}): {dt:6.1f} s, {len(report.rows)} checks, {'PASS' if report.passed else 'FAIL'}")
    print(f"validate --quick: {total:.1f} s (target <= {TARGET_S:g} s: {'met' if total <= TARGET_S else 'NOT met'})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
