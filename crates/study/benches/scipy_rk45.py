"""Case A without a limiter (paper Fig. 12: 20 s, a -1.59 rad grid phase jump at 8 s) with
SciPy's RK45, for the speed ratio of issue 17 (docs/equations.md §8.5).

The same quasi-static model as `gfmswing run cases/paper/case-a-none.toml`: E_ref = 1 behind
Z_Σ = Z_tr + Z_l + Z_g to the grid V_g = 1∠−δ (eq. M1, eq. 28–30), the APCL
2H dΔω/dt = P0 − P − Δω/D_p with Δω held in ±Δω_max (eq. 25–26, M7: the clamp in the
right-hand side, as a script would write it), dδ/dt = ω_n Δω; the phase jump moves δ by
+1.59 rad between two solve_ivp calls. Tolerances as gfmswing's defaults (rtol 1e-8,
atol 1e-10). Prints the median wall time of the runs and max δ (compare with
`max_delta_deg` in gfmswing's summary.json: 119.03°).

    python3 -m venv target/scipy-bench
    target/scipy-bench/bin/pip install numpy==2.1.3 scipy==1.14.1
    target/scipy-bench/bin/python crates/study/benches/scipy_rk45.py
"""
import cmath
import math
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

Z = (cmath.rect(0.16, math.radians(88.57)) + cmath.rect(0.6, math.radians(84.29))
     + cmath.rect(0.3, math.radians(84.29)))
H, DP, P0, DW_MAX = 7.0, 0.05, 0.45, 0.01
WN = 2.0 * math.pi * 50.0


def power(delta):
    i = (1.0 - cmath.rect(1.0, -delta)) / Z
    return (1.0 * i.conjugate()).real


def rhs(_t, x):
    delta, dw = x
    acc = (P0 - power(delta) - dw / DP) / (2.0 * H)
    if (dw >= DW_MAX and acc > 0.0) or (dw <= -DW_MAX and acc < 0.0):
        acc = 0.0
    return [WN * dw, acc]


def equilibrium():
    lo, hi = 0.0, math.pi / 2.0
    for _ in range(200):
        m = 0.5 * (lo + hi)
        lo, hi = (m, hi) if power(m) < P0 else (lo, m)
    return 0.5 * (lo + hi)


def run():
    d0 = equilibrium()
    a = solve_ivp(rhs, (0.0, 8.0), [d0, 0.0], method="RK45", rtol=1e-8, atol=1e-10)
    x = a.y[:, -1].copy()
    x[0] += 1.59
    b = solve_ivp(rhs, (8.0, 20.0), x, method="RK45", rtol=1e-8, atol=1e-10,
                  dense_output=False)
    return max(np.max(a.y[0]), np.max(b.y[0])), a.nfev + b.nfev


def main():
    times = []
    for _ in range(15):
        t0 = time.perf_counter()
        dmax, nfev = run()
        times.append(time.perf_counter() - t0)
    print(f"scipy RK45 Case A none 20 s: median {statistics.median(times) * 1e3:.1f} ms "
          f"(min {min(times) * 1e3:.1f} ms, {nfev} evaluations), max δ {math.degrees(dmax):.4f}°")


if __name__ == "__main__":
    main()
