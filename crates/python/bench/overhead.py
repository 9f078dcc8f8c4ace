"""Python overhead of the package against the Rust API, timed in the same process.

    python crates/python/bench/overhead.py [--repeats 30] [--sweep-repeats 3] [--threads 2]

Run: the paper's Case A (variable VI), a 20-s phasor run at the 1-ms step (20 002 rows).
`gfmswing.run(sc).summary` against `gfmswing_study::run::run` (timed in Rust, no Python in
the loop, `_native.rust_run_seconds`), and `gfmswing.run(sc).trace` (the DataFrame) against
`run` + `store::run_files::run_trace_table` (the same table built in Rust). Interleaved,
the best of N (the machine is shared).

Sweep: 1 000 points (H 1-16 s x D_p 0.01-0.32, 40 x 25) of the same case through
`gfmswing.sweep(dict, progress=True)` (the progress polling and the DataFrame included)
against `gfmswing_study::sweep::run_sweep` (`_native.rust_sweep_seconds`). Best of N.

The sweep's overhead is also measured inside each call (the Rust seconds of the native
call `gfmswing.sweep` makes, against the call's wall time), which the machine's other work
does not disturb. Figures: docs/python.md, "Speed".
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import gfmswing
from gfmswing import _native

SWEEP = {
    "name": "overhead-1000",
    "base": "case-a-variable",
    "axes": [
        {"kind": "linear", "field": "controls.h_s", "start": 1.0, "stop": 16.0, "n": 40},
        {"kind": "log", "field": "controls.d_p", "start": 0.01, "stop": 0.32, "n": 25},
    ],
}


def timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--sweep-repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()

    sc = gfmswing.paper_case("case-a-variable")
    gfmswing.run(sc).trace  # warm up (page faults, imports)
    # Interleaved, and the best of each: the machine is shared, and the minimum is the
    # figure least disturbed by other work.
    rust, rust_table, py_summary, py_trace = [], [], [], []
    for _ in range(args.repeats):
        a, b = _native.rust_run_seconds(sc, 1)
        rust += a
        rust_table += b
        py_summary.append(timed(lambda: gfmswing.run(sc).summary))
        py_trace.append(timed(lambda: gfmswing.run(sc).trace))
    m = min
    print(f"run, 20-s phasor Case A ({gfmswing.run(sc).summary['rows']} rows), best of {args.repeats}:")
    print(f"  Rust run            {m(rust) * 1e3:8.2f} ms")
    print(f"  Python run+summary  {m(py_summary) * 1e3:8.2f} ms   overhead {100 * (m(py_summary) / m(rust) - 1):+.1f} %")
    print(f"  Rust run+table      {m(rust_table) * 1e3:8.2f} ms")
    print(f"  Python run+trace DF {m(py_trace) * 1e3:8.2f} ms   overhead {100 * (m(py_trace) / m(rust_table) - 1):+.1f} %")

    spec = gfmswing._sweep_spec(SWEEP, {})
    assert len(spec) == 1000
    # The Rust time inside each `gfmswing.sweep` call, recorded by wrapping the native call
    # it makes: wall time minus that is Python's share, free of the machine's noise.
    inner = []
    real = _native.run_sweep_native

    def recording(*a, **k):
        cols, secs = real(*a, **k)
        inner.append(secs)
        return cols, secs

    _native.run_sweep_native = recording
    rs, ps = [], []
    for _ in range(args.sweep_repeats):
        rs.append(_native.rust_sweep_seconds(spec, args.threads))
        ps.append(timed(lambda: gfmswing.sweep(SWEEP, threads=args.threads, progress=True)))
    _native.run_sweep_native = real
    share = [p - i for p, i in zip(ps, inner)]
    print(f"sweep, 1000 points on {args.threads} threads, best of {args.sweep_repeats}:")
    print(f"  Rust run_sweep      {min(rs):8.3f} s")
    print(f"  Python sweep (DF)   {min(ps):8.3f} s   overhead {100 * (min(ps) / min(rs) - 1):+.1f} % (between calls: the machine's noise)")
    print(f"  within each call: Rust {min(inner):.3f} s, Python's share {max(share) * 1e3:.1f} ms at most"
          f" ({100 * max(s / i for s, i in zip(share, inner)):+.2f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
