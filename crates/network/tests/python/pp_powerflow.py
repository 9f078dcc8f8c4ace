"""Power flow of a MATPOWER case file by pandapower, the oracle of
crates/network/tests/powerflow_pandapower.rs.

Usage: pp_powerflow.py CASE.m [--q-limits]
Prints JSON: {"bus": [numbers], "vm_pu": [...], "va_deg": [...], "iterations": n}.

The file is read by pandapower's MATPOWER converter (through matpowercaseframes), the
same file our reader reads. Newton-Raphson, flat start, the π transformer model (the
MATPOWER branch model), voltage angles with phase shifts, a tolerance of 1e-9 MVA (1e-11 pu
on a 100 MVA base); generator Q limits enforced only with --q-limits (pandapower switches
every violating generator bus to PQ at its limit and solves again, as MATPOWER's
pf.enforce_q_lims = 1 does).
"""
import json
import sys
import warnings

warnings.filterwarnings("ignore")
import logging

logging.disable(logging.WARNING)

import pandapower as pp
from pandapower.converter.matpower import from_mpc


def main():
    net = from_mpc(sys.argv[1], f_hz=50)
    pp.runpp(
        net,
        algorithm="nr",
        calculate_voltage_angles=True,
        init="flat",
        tolerance_mva=1e-9,
        max_iteration=30,
        trafo_model="pi",
        enforce_q_lims="--q-limits" in sys.argv[2:],
        numba=False,
    )
    if not net.converged:
        sys.exit("pandapower did not converge")
    res = net.res_bus.sort_index()
    # from_ppc numbers pandapower's buses by MATPOWER bus number minus one.
    out = {
        "bus": [int(i) + 1 for i in res.index],
        "vm_pu": [float(v) for v in res.vm_pu],
        "va_deg": [float(v) for v in res.va_degree],
        "iterations": int(net._ppc["iterations"]),
    }
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
