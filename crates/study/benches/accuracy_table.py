"""Compare two folders of sweep results point by point (issue 17 item 4): the adaptive engine
at its defaults against a fine fixed-step reference, for the table in docs/sweeps.md.

    for s in case-a-h-dp-{none,variable,adaptive} case-d-zl-zg-{none,variable,adaptive}; do
      gfmswing sweep sweeps/$s.toml --out acc/ad_$s --yes
      gfmswing sweep sweeps/$s.toml --out acc/ref_$s --yes --set solver.method=rk4 --set solver.step_s=5e-5
    done
    python3 crates/study/benches/accuracy_table.py acc

Reads `results.csv` (standard library only). Equal: verdict, ground truth, pole slips, error;
max δ within 0.01° where no slip; first trip within one processing instant (1 ms); the
largest difference in the first pole slip's time (the adaptive engine's is where δ passes
180° + k·360° on the dense output, the reference's the first 0.05-ms row beyond it); the
largest difference in max |I| (pu).
"""
import csv
import sys
from pathlib import Path

DT = 1e-3


def rows(p):
    with open(p / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def slip(c):
    """The largest first-slip difference, over how many slipping points."""
    if not c["n_slip"]:
        return "— (no slip)"
    return f"{c['max_dslip'] * 1e3:.3f} ms ({c['n_slip']})"


def main(root):
    root = Path(root)
    total = {"points": 0, "errors": 0, "verdict": 0, "truth": 0, "slips": 0, "trip_shift": 0,
             "trip_other": 0, "max_ddelta": 0.0, "max_dslip": 0.0, "n_slip": 0, "max_di": 0.0}
    for ad in sorted(root.glob("ad_*")):
        ref = root / ("ref_" + ad.name[3:])
        a_rows, r_rows = rows(ad), rows(ref)
        assert len(a_rows) == len(r_rows), ad
        c = {k: 0 for k in total}
        c["max_ddelta"] = 0.0
        c["max_dslip"] = 0.0
        c["n_slip"] = 0
        c["max_di"] = 0.0
        for a, r in zip(a_rows, r_rows):
            c["points"] += 1
            if a["error"] or r["error"]:
                c["errors"] += 1
                assert a["error"] == r["error"], (ad.name, a["point"], a["error"], r["error"])
                continue
            c["verdict"] += a["verdict"] != r["verdict"]
            c["truth"] += a["ground_truth"] != r["ground_truth"]
            c["slips"] += a["pole_slips"] != r["pole_slips"]
            if a["pole_slips"] == "0" and r["pole_slips"] == "0":
                c["max_ddelta"] = max(c["max_ddelta"],
                                      abs(float(a["max_delta_deg"]) - float(r["max_delta_deg"])))
            c["max_di"] = max(c["max_di"], abs(float(a["max_i_pu"]) - float(r["max_i_pu"])))
            if a["first_slip_s"] and r["first_slip_s"]:
                c["n_slip"] += 1
                c["max_dslip"] = max(c["max_dslip"],
                                     abs(float(a["first_slip_s"]) - float(r["first_slip_s"])))
            ta, tr = a["first_trip_s"], r["first_trip_s"]
            if ta != tr:
                if ta and tr and abs(float(ta) - float(tr)) <= DT * (1 + 1e-6):
                    c["trip_shift"] += 1
                else:
                    c["trip_other"] += 1
        print(f"| {ad.name[3:]} | {c['points']} | {c['errors']} | {c['verdict']} | {c['truth']} | "
              f"{c['slips']} | {c['max_ddelta']:.1e}° | {slip(c)} | {c['max_di']:.1e} | {c['trip_shift']} | "
              f"{c['trip_other']} |")
        for k in total:
            total[k] = max(total[k], c[k]) if k.startswith("max_") else total[k] + c[k]
    t = total
    print(f"| all | {t['points']} | {t['errors']} | {t['verdict']} | {t['truth']} | {t['slips']} | "
          f"{t['max_ddelta']:.1e}° | {slip(t)} | {t['max_di']:.1e} | {t['trip_shift']} | "
          f"{t['trip_other']} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "acc")
