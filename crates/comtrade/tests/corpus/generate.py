"""Writes the hand-made records of this corpus (see README.md): vendor-style names, layouts
and the deviations field records show. Deterministic; run from this folder:

    python3 generate.py

Every record is a 3-phase fault: 3 cycles of load (V = 1.0 pu, I = 0.5 pu at 30° lag),
then V = 0.4 pu, I = 4 pu at 80° lag. Values are primary unless a record says otherwise.
"""

import math
import struct

SQ2, SQ3 = math.sqrt(2), math.sqrt(3)


def waves(f, rate, n, kv, mva, v_pu=1.0, fault_at=None):
    """Per sample: va, vb, vc (V), ia, ib, ic (A), vs (V) and i_n (A)."""
    vbase = kv * 1e3 / SQ3
    ibase = mva * 1e6 / (SQ3 * kv * 1e3)
    fault_at = 3 / f if fault_at is None else fault_at
    out = []
    for k in range(n):
        t = k / rate
        fault = t >= fault_at
        vm, im, lag = (0.4, 4.0, 80.0) if fault else (v_pu, 0.5, 30.0)
        row = []
        for p in range(3):
            th = 2 * math.pi * f * t - p * 2 * math.pi / 3
            row.append(SQ2 * vm * vbase * math.cos(th))
        for p in range(3):
            th = 2 * math.pi * f * t - p * 2 * math.pi / 3 - math.radians(lag)
            row.append(SQ2 * im * ibase * math.cos(th))
        row.append(SQ2 * v_pu * vbase * math.cos(2 * math.pi * f * t))  # VS: sync, phase A
        row.append(0.02 * ibase * math.cos(2 * math.pi * f * t))  # small residual
        out.append(row)
    return out


def channel_scale(values, fmt):
    lo, hi = min(values), max(values)
    if fmt == "FLOAT32":
        return 1.0, 0.0
    r = {"ASCII": 99998, "BINARY": 32767, "BINARY32": 2147483647}[fmt]
    a = (hi - lo) / 2 / r or 1.0
    return a, (hi + lo) / 2


def write(name, *, station, device, rev, fmt, f, rate, n, kv, mva, chans, status=(),
          v_pu=1.0, lf=None, start="01/07/2021,10:20:30.000000", trigger=None,
          extra_lines=(), status_lines=None, encoding="ascii", number_from=1,
          stamps=None, dos_eof=0, missing=(), rates_line=None, unit_scale=None,
          secondary=None, nl="\r\n"):
    """chans: (ch_id, ph, ccbm, unit, source column, unit divisor)."""
    rows = waves(f, rate, n, kv, mva, v_pu)
    cols = []
    for (_, _, _, _, src, div) in chans:
        cols.append([r[src] / div for r in rows])
    if secondary:
        cols = [[v / secondary[i] for v in c] for i, c in enumerate(cols)]
    scales = [channel_scale(c, fmt) for c in cols]
    lines = []
    lines.append(",".join([station, device] + ([rev] if rev else [])))
    lines.append("%d,%dA,%dD" % (len(chans) + len(status), len(chans), len(status)))
    for i, ((cid, ph, ccbm, unit, _, _), (a, b)) in enumerate(zip(chans, scales)):
        r = {"ASCII": 99998, "BINARY": 32767, "BINARY32": 2147483647, "FLOAT32": 0}[fmt]
        mn, mx = (-r, r) if r else (min(cols[i]), max(cols[i]))
        fields = [str(i + 1), cid, ph, ccbm, unit, repr(a), repr(b), "0", "%g" % mn, "%g" % mx]
        if rev != "" and rev is not None:
            if secondary:
                fields += [repr(secondary[i]), "1", "S"]
            else:
                fields += ["1", "1", "P"]
        lines.append(",".join(fields))
    for j, s in enumerate(status):
        if status_lines == 4:
            lines.append("%d,%s,,0" % (j + 1, s))
        elif not rev:
            lines.append("%d,%s,0" % (j + 1, s))
        else:
            lines.append("%d,%s,,,0" % (j + 1, s))
    lines.append("%g" % (f if lf is None else lf))
    if rates_line:
        lines.extend(rates_line)
    else:
        lines.append("1")
        lines.append("%g,%d" % (rate, n))
    lines.append(start)
    lines.append(trigger or start[:-9] + "%09.6f" % (30 + 3 / f))
    lines.append(fmt)
    if rev:
        lines.append("1")
    lines.extend(extra_lines)
    with open(name + ".cfg", "wb") as fh:
        fh.write((nl.join(lines) + nl).encode(encoding))
    recs = []
    for k in range(n):
        ts = int(round(k * 1e6 / rate)) if stamps is None else stamps(k)
        raw = []
        for i, (a, b) in enumerate(scales):
            x = (cols[i][k] - b) / a
            if (k, i) in missing:
                raw.append(None)
            else:
                raw.append(x if fmt == "FLOAT32" else int(round(x)))
        recs.append((k + number_from, ts, raw))
    nd = len(status)
    if fmt == "ASCII":
        out = []
        for num, ts, raw in recs:
            vals = ["99999" if x is None else str(x) for x in raw] + ["0"] * nd
            out.append(",".join([str(num), str(ts)] + vals))
        data = (nl.join(out) + nl).encode()
    else:
        data = b""
        code = {"BINARY": "<h", "BINARY32": "<i", "FLOAT32": "<f"}[fmt]
        miss = {"BINARY": -32768, "BINARY32": -2147483648, "FLOAT32": float("nan")}[fmt]
        for num, ts, raw in recs:
            data += struct.pack("<II", num, ts & 0xFFFFFFFF)
            for x in raw:
                data += struct.pack(code, miss if x is None else x)
            data += b"\0\0" * ((nd + 15) // 16)
    data += b"\x1a" * dos_eof
    with open(name + ".dat", "wb") as fh:
        fh.write(data)


V = lambda i: i          # source columns: 0-2 voltages, 3-5 currents, 6 VS, 7 IN
I = lambda i: 3 + i
KV, KA = 1e3, 1e3


def main():
    # SEL-311C style: VA VB VC VS, IA IB IC IN; 1999; ASCII; 60 Hz; 230 kV; VS is the
    # synchronising voltage (not phase B).
    write("sel_311c_vs", station="SUBSTATION 12", device="SEL-311C", rev="1999", fmt="ASCII",
          f=60, rate=960, n=192, kv=230, mva=100,
          chans=[("IA", "", "", "A", I(0), 1), ("IB", "", "", "A", I(1), 1),
                 ("IC", "", "", "A", I(2), 1), ("IN", "", "", "A", 7, 1),
                 ("VA", "", "", "kV", V(0), KV), ("VB", "", "", "kV", V(1), KV),
                 ("VC", "", "", "kV", V(2), KV), ("VS", "", "", "kV", 6, KV)],
          status=["TRIP", "52A"])
    # GE UR (D60) style: source-bank prefixes F1/F5, Vx auxiliary, rev_year 2001.
    write("ge_d60_rev2001", station="GE D60 LINE 4", device="D60", rev="2001", fmt="BINARY",
          f=60, rate=1920, n=384, kv=345, mva=100,
          chans=[("F1 VA", "", "", "V", V(0), 1), ("F1 VB", "", "", "V", V(1), 1),
                 ("F1 VC", "", "", "V", V(2), 1), ("F1 VX", "", "", "V", 6, 1),
                 ("F5 IA", "", "", "A", I(0), 1), ("F5 IB", "", "", "A", I(1), 1),
                 ("F5 IC", "", "", "A", I(2), 1), ("F5 IG", "", "", "A", 7, 1)],
          status=["TRIP OP", "BKR CLSD"])
    # ABB REL670 style: bay-prefixed IEC names, 2013 BINARY32, time code NA, tmq 0000.
    write("abb_rel670_iec", station="ABB REL670 BAY E03", device="REL670", rev="2013",
          fmt="BINARY32", f=50, rate=1000, n=200, kv=400, mva=100,
          chans=[("LINE_UL1", "", "", "kV", V(0), KV), ("LINE_UL2", "", "", "kV", V(1), KV),
                 ("LINE_UL3", "", "", "kV", V(2), KV), ("LINE_IL1", "", "", "A", I(0), 1),
                 ("LINE_IL2", "", "", "A", I(1), 1), ("LINE_IL3", "", "", "A", I(2), 1),
                 ("LINE_IN", "", "", "A", 7, 1)],
          extra_lines=["NA,NA", "0000,0"])
    # Siemens 7SA style: UL1E..UL3E, IL1..IL3, IE, UEN; 1999 ASCII; 4-field status lines.
    write("siemens_7sa_status4", station="UW NORD", device="7SA522", rev="1999",
          fmt="ASCII", f=50, rate=1000, n=200, kv=110, mva=100,
          chans=[("UL1E", "", "", "kV", V(0), KV), ("UL2E", "", "", "kV", V(1), KV),
                 ("UL3E", "", "", "kV", V(2), KV), ("UEN", "", "", "kV", 6, KV * 10),
                 ("IL1", "", "", "A", I(0), 1), ("IL2", "", "", "A", I(1), 1),
                 ("IL3", "", "", "A", I(2), 1), ("IE", "", "", "A", 7, 1)],
          status=["Relay TRIP", "Relay PICKUP"], status_lines=4)
    # NR PCS-931 style: GBK names, 3U0/3I0, BINARY, DOS end-of-file padding.
    write("nr_pcs931_gbk", station="500kV变电站", device="PCS-931", rev="1999",
          fmt="BINARY", f=50, rate=1200, n=240, kv=500, mva=100,
          chans=[("线路A相电压", "A", "", "kV", V(0), KV), ("线路B相电压", "B", "", "kV", V(1), KV),
                 ("线路C相电压", "C", "", "kV", V(2), KV), ("线路3U0", "", "", "kV", 6, KV * 10),
                 ("线路A相电流", "A", "", "A", I(0), 1), ("线路B相电流", "B", "", "A", I(1), 1),
                 ("线路C相电流", "C", "", "A", I(2), 1), ("线路3I0", "", "", "A", 7, 1)],
          status=["跳A"], encoding="gbk", dos_eof=3)
    # Russian terminal style (Ekra-like): cp1251 names, rev_year 1997.
    write("ru_terminal_cp1251", station="ПС Северная", device="ЭКРА БЭ2704", rev="1997",
          fmt="ASCII", f=50, rate=1000, n=200, kv=220, mva=100,
          chans=[("Ua ВЛ", "", "", "kV", V(0), KV), ("Ub ВЛ", "", "", "kV", V(1), KV),
                 ("Uc ВЛ", "", "", "kV", V(2), KV), ("Ia ВЛ", "", "", "A", I(0), 1),
                 ("Ib ВЛ", "", "", "A", I(1), 1), ("Ic ВЛ", "", "", "A", I(2), 1),
                 ("3I0 ВЛ", "", "", "A", 7, 1)],
          encoding="cp1251")
    # Sepam style: V1 V2 V3, I1 I2 I3, I0; ph "1" on every channel; rev_year 2000.
    write("sepam_ph1_rev2000", station="POSTE HTA", device="SEPAM S80", rev="2000",
          fmt="ASCII", f=50, rate=800, n=160, kv=20, mva=100,
          chans=[("V1", "1", "", "V", V(0), 1), ("V2", "1", "", "V", V(1), 1),
                 ("V3", "1", "", "V", V(2), 1), ("I1", "1", "", "A", I(0), 1),
                 ("I2", "1", "", "A", I(1), 1), ("I3", "1", "", "A", I(2), 1),
                 ("I0", "1", "", "A", 7, 1)])
    # RTDS style: node-prefixed names, FLOAT32, samples numbered from 0 (one more record
    # than endsamp declares).
    write("rtds_float32_from0", station="RTDS RACK 2", device="GTFPGA", rev="2013",
          fmt="FLOAT32", f=60, rate=3840, n=769, kv=230, mva=100,
          chans=[("BUS2VA", "", "", "kV", V(0), KV), ("BUS2VB", "", "", "kV", V(1), KV),
                 ("BUS2VC", "", "", "kV", V(2), KV), ("BUS2IA", "", "", "kA", I(0), KA),
                 ("BUS2IB", "", "", "kA", I(1), KA), ("BUS2IC", "", "", "kA", I(2), KA)],
          rates_line=["1", "3840,768"], number_from=0, extra_lines=["0,0", "0,0"])
    # PSCAD style: Ea Eb Ec, Ia Ib Ic in kV / kA.
    write("pscad_ea_ka", station="PSCAD", device="Main", rev="1999", fmt="ASCII", f=50,
          rate=2000, n=400, kv=132, mva=100,
          chans=[("Ea", "", "", "kV", V(0), KV), ("Eb", "", "", "kV", V(1), KV),
                 ("Ec", "", "", "kV", V(2), KV), ("Ia", "", "", "kA", I(0), KA),
                 ("Ib", "", "", "kA", I(1), KA), ("Ic", "", "", "kA", I(2), KA)])
    # ATP style: 1991 layout (mm/dd/yy, 10-field channels, 3-field status), LINE1-prefixed.
    write("atp_1991_prefix", station="ATP", device="TPBIG", rev="", fmt="ASCII", f=60,
          rate=3000, n=600, kv=138, mva=100,
          chans=[("LINE1VA", "", "", "V", V(0), 1), ("LINE1VB", "", "", "V", V(1), 1),
                 ("LINE1VC", "", "", "V", V(2), 1), ("LINE1IA", "", "", "A", I(0), 1),
                 ("LINE1IB", "", "", "A", I(1), 1), ("LINE1IC", "", "", "A", I(2), 1)],
          status=["BRK"], start="07/01/21,10:20:30.000000")
    # PMU/DFR export: garbage and negative time stamps although a rate is given.
    write("dfr_bad_timestamps", station="DFR 7", device="BEN6000", rev="1999",
          fmt="ASCII", f=60, rate=1440, n=288, kv=138, mva=100,
          chans=[("VA PMU", "A", "", "kV", V(0), KV), ("VB PMU", "B", "", "kV", V(1), KV),
                 ("VC PMU", "C", "", "kV", V(2), KV), ("IA PMU", "A", "", "A", I(0), 1),
                 ("IB PMU", "B", "", "A", I(1), 1), ("IC PMU", "C", "", "A", I(2), 1)],
          stamps=lambda k: -1000 - k)
    # A 6-kV generator record (replayed on the default 400 kV base: implausible).
    write("gen_6kv", station="GEN 3", device="DFR G3", rev="1999", fmt="BINARY", f=50,
          rate=1000, n=200, kv=6, mva=50,
          chans=[("UA", "", "", "V", V(0), 1), ("UB", "", "", "V", V(1), 1),
                 ("UC", "", "", "V", V(2), 1), ("IA", "", "", "A", I(0), 1),
                 ("IB", "", "", "A", I(1), 1), ("IC", "", "", "A", I(2), 1)])
    # Missing samples (99999) in va and ia.
    write("missing_99999", station="S", device="REC", rev="1999", fmt="ASCII", f=50,
          rate=1000, n=200, kv=400, mva=100,
          chans=[("VA", "", "", "kV", V(0), KV), ("VB", "", "", "kV", V(1), KV),
                 ("VC", "", "", "kV", V(2), KV), ("IA", "", "", "A", I(0), 1),
                 ("IB", "", "", "A", I(1), 1), ("IC", "", "", "A", I(2), 1)],
          missing=[(100, 0), (101, 0), (102, 3), (150, 1)])
    # lf = 0 and a 1970 placeholder trigger.
    write("lf0_trigger1970", station="S", device="REC", rev="1999", fmt="ASCII", f=50,
          rate=1000, n=200, kv=400, mva=100, lf=0, trigger="01/01/1970,00:00:00.000000",
          chans=[("VA", "", "", "kV", V(0), KV), ("VB", "", "", "kV", V(1), KV),
                 ("VC", "", "", "kV", V(2), KV), ("IA", "", "", "A", I(0), 1),
                 ("IB", "", "", "A", I(1), 1), ("IC", "", "", "A", I(2), 1)])
    # Two rate segments, the time stamps showing a 50 ms gap between them.
    write("multirate_gap", station="S", device="DFR", rev="1999", fmt="ASCII", f=50,
          rate=1000, n=200, kv=400, mva=100,
          rates_line=["2", "1000,100", "1000,200"],
          stamps=lambda k: k * 1000 + (50000 if k >= 100 else 0),
          chans=[("VA", "", "", "kV", V(0), KV), ("VB", "", "", "kV", V(1), KV),
                 ("VC", "", "", "kV", V(2), KV), ("IA", "", "", "A", I(0), 1),
                 ("IB", "", "", "A", I(1), 1), ("IC", "", "", "A", I(2), 1)])
    # Units spelled "volt" and "ampere", and left empty.
    write("units_spelled", station="S", device="REC", rev="1999", fmt="ASCII", f=50,
          rate=1000, n=200, kv=400, mva=100,
          chans=[("VA", "", "", "volt", V(0), 1), ("VB", "", "", "volt", V(1), 1),
                 ("VC", "", "", "", V(2), 1), ("IA", "", "", "ampere", I(0), 1),
                 ("IB", "", "", "ampere", I(1), 1), ("IC", "", "", "", I(2), 1)])
    # R/S/T naming with a bay prefix: "HV Bus VR".
    write("hv_bus_rst", station="S", device="REC", rev="2013", fmt="BINARY", f=50,
          rate=1000, n=200, kv=220, mva=100, extra_lines=["0,0", "0,0"],
          chans=[("HV Bus VR", "", "", "kV", V(0), KV), ("HV Bus VS", "", "", "kV", V(1), KV),
                 ("HV Bus VT", "", "", "kV", V(2), KV), ("HV Bus IR", "", "", "A", I(0), 1),
                 ("HV Bus IS", "", "", "A", I(1), 1), ("HV Bus IT", "", "", "A", I(2), 1)])
    # Two lines' currents and one set of voltages: ambiguous currents.
    write("two_lines_ambiguous", station="S", device="REC", rev="1999", fmt="ASCII", f=50,
          rate=1000, n=100, kv=400, mva=100,
          chans=[("VA", "", "", "kV", V(0), KV), ("VB", "", "", "kV", V(1), KV),
                 ("VC", "", "", "kV", V(2), KV), ("LINE1 IA", "", "", "A", I(0), 1),
                 ("LINE1 IB", "", "", "A", I(1), 1), ("LINE1 IC", "", "", "A", I(2), 1),
                 ("LINE2 IA", "", "", "A", I(0), 1), ("LINE2 IB", "", "", "A", I(1), 1),
                 ("LINE2 IC", "", "", "A", I(2), 1)])
    # Secondary values (PS = S, VT 3500:1, CT 1000:1), names VAN/VBN/VCN, Ia.
    write("secondary_van", station="S", device="REC", rev="1999", fmt="BINARY", f=60,
          rate=960, n=192, kv=345, mva=100, secondary=[3000, 3000, 3000, 400, 400, 400],
          chans=[("VAN", "", "", "V", V(0), 1), ("VBN", "", "", "V", V(1), 1),
                 ("VCN", "", "", "V", V(2), 1), ("Ia", "", "", "A", I(0), 1),
                 ("Ib", "", "", "A", I(1), 1), ("Ic", "", "", "A", I(2), 1)])


if __name__ == "__main__":
    main()
