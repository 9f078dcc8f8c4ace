"""Cross-check of the gfmswing-comtrade reader and writer against the Python `comtrade`
package (version 0.2.0, which only reads).

    python3 comtrade_check.py read DIR    # load every .cfg/.cff in DIR with `comtrade`,
                                          # print what it read as JSON
    python3 comtrade_check.py probe DIR   # the same, but a record the package refuses is
                                          # {"ok": false, "error": ...}, not a failure
    python3 comtrade_check.py write DIR   # write records with this script's own writer
                                          # (struct and text, no gfmswing code involved)

Floats are printed as repr() strings (exact), missing values as null.
"""

import json
import math
import os
import random
import struct
import sys
import warnings

import comtrade


def num(x):
    return None if isinstance(x, float) and math.isnan(x) else repr(float(x))


def stamp(t):
    return [t.year, t.month, t.day, t.hour, t.minute, t.second, t.microsecond]


def dump(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = comtrade.Comtrade(ignore_warnings=True, use_double_precision=True)
        rec.load(path)
    cfg = rec.cfg
    return {
        "station_name": rec.station_name,
        "rec_dev_id": rec.rec_dev_id,
        "rev_year": rec.rev_year,
        "ft": rec.ft,
        "frequency": num(rec.frequency),
        "timemult": num(cfg.timemult),
        "sample_rates": [[num(s), int(e)] for s, e in cfg.sample_rates],
        "start": stamp(rec.start_timestamp),
        "trigger": stamp(rec.trigger_timestamp),
        "trigger_time": num(rec.trigger_time),
        "time_code": str(cfg._time_code),
        "local_code": str(cfg._local_code),
        "tmq_code": str(cfg._tmq_code),
        "leap_second": str(cfg._leap_second),
        "analog_channels": [
            {
                "n": c.n, "name": c.name, "ph": c.ph, "ccbm": c.ccbm, "uu": c.uu,
                "a": num(c.a), "b": num(c.b), "skew": num(c.skew),
                "cmin": num(c.cmin), "cmax": num(c.cmax),
                "primary": num(c.primary), "secondary": num(c.secondary), "pors": c.pors,
            }
            for c in cfg.analog_channels
        ],
        "status_channels": [
            {"n": c.n, "name": c.name, "ph": c.ph, "ccbm": c.ccbm, "y": int(c.y)}
            for c in cfg.status_channels
        ],
        "total_samples": rec.total_samples,
        "time": [num(t) for t in rec.time],
        "analog": [[num(v) for v in ch] for ch in rec.analog],
        "status": [[int(v) for v in ch] for ch in rec.status],
    }


def probe(folder):
    """Every record in DIR: what the package read, or the error it raised."""
    out = {}
    for name in sorted(os.listdir(folder)):
        if name.lower().endswith((".cfg", ".cff")):
            try:
                out[name] = {"ok": True, **dump(os.path.join(folder, name))}
            except Exception as e:  # noqa: BLE001 - any refusal counts as "not read"
                out[name] = {"ok": False, "error": "%s: %s" % (type(e).__name__, e)}
    json.dump(out, sys.stdout)


def read(folder):
    out = {}
    for name in sorted(os.listdir(folder)):
        if name.lower().endswith((".cfg", ".cff")):
            out[name] = dump(os.path.join(folder, name))
    json.dump(out, sys.stdout)


# ---------------------------------------------------------------------------------------
# An independent writer.

def cfg_text(rev, analog, status, lf, rates, start, trigger, ft, timemult=None,
             time_codes=None, nl="\r\n", nrates_zero=False):
    lines = []
    lines.append("STATION PY,DEVICE PY" + ("" if rev == "1991" else "," + rev))
    lines.append("%d,%dA,%dD" % (len(analog) + len(status), len(analog), len(status)))
    for c in analog:
        fields = [str(c["n"]), c["name"], c["ph"], c["ccbm"], c["uu"], c["a"], c["b"],
                  c["skew"], c["min"], c["max"]]
        if rev != "1991":
            fields += [c["primary"], c["secondary"], c["ps"]]
        lines.append(",".join(fields))
    for c in status:
        if rev == "1991":
            lines.append("%d,%s,%d" % (c["n"], c["name"], c["y"]))
        else:
            lines.append("%d,%s,%s,%s,%d" % (c["n"], c["name"], c["ph"], c["ccbm"], c["y"]))
    lines.append(lf)
    lines.append("0" if nrates_zero else str(len(rates)))
    for r in rates:
        lines.append("%s,%d" % r)
    lines.append(start)
    lines.append(trigger)
    lines.append(ft)
    if rev != "1991":
        lines.append(timemult or "1")
    if rev == "2013" and time_codes:
        lines.extend(time_codes)
    return nl.join(lines) + nl


def analog_ch(n, name, ph, uu, a, b, mn, mx, primary="1", secondary="1", ps="P", skew="0",
              ccbm="BAY 1"):
    return {"n": n, "name": name, "ph": ph, "ccbm": ccbm, "uu": uu, "a": a, "b": b,
            "skew": skew, "min": mn, "max": mx, "primary": primary, "secondary": secondary,
            "ps": ps}


def status_ch(n, name, y=0, ph="", ccbm=""):
    return {"n": n, "name": name, "ph": ph, "ccbm": ccbm, "y": y}


def raw_values(rng, n, lo, hi, avoid=()):
    out = []
    for _ in range(n):
        v = rng.randint(lo, hi)
        while v in avoid:
            v = rng.randint(lo, hi)
        out.append(v)
    return out


def ascii_dat(raw, status, stamps, nl="\r\n", missing=None):
    rows = []
    for k in range(len(stamps)):
        vals = [str(k + 1), "" if stamps[k] is None else str(stamps[k])]
        for ch in raw:
            v = ch[k]
            vals.append(missing if v is None else str(v))
        for ch in status:
            vals.append(str(ch[k]))
        rows.append(",".join(vals))
    return nl.join(rows) + nl


def binary_dat(raw, status, stamps, code, missing):
    out = bytearray()
    words = (len(status) + 15) // 16
    for k in range(len(stamps)):
        out += struct.pack("<II", k + 1, 0xFFFFFFFF if stamps[k] is None else stamps[k])
        for ch in raw:
            v = ch[k]
            out += struct.pack("<" + code, missing if v is None else v)
        for w in range(words):
            word = 0
            for bit in range(16):
                d = 16 * w + bit
                if d < len(status) and status[d][k]:
                    word |= 1 << bit
            out += struct.pack("<H", word)
    return bytes(out)


def write(folder):
    rng = random.Random(20240713)
    os.makedirs(folder, exist_ok=True)

    def save(name, cfg, dat, binary):
        with open(os.path.join(folder, name + ".cfg"), "w", newline="") as f:
            f.write(cfg)
        with open(os.path.join(folder, name + ".dat"), "wb" if binary else "w",
                  **({} if binary else {"newline": ""})) as f:
            f.write(dat)

    def status_values(nd, n):
        return [[rng.randint(0, 1) for _ in range(n)] for _ in range(nd)]

    # 1991 ASCII: mm/dd/yy dates, 10-field analog lines, 3-field status lines.
    n = 24
    an = [analog_ch(1, "IA", "A", "A", "0.125", "-3", "-999", "999"),
          analog_ch(2, "VA", "A", "kV", "0.5", "0", "-999", "999", skew="12.5")]
    st = [status_ch(1, "TRIP"), status_ch(2, "52A"), status_ch(3, "52B")]
    raw = [raw_values(rng, n, -999, 999) for _ in an]
    sv = status_values(len(st), n)
    save("py1991a",
         cfg_text("1991", an, st, "60", [("1200", n)], "07/13/99,10:20:30.123456",
                  "07/13/99,10:20:30.200000", "ASCII"),
         ascii_dat(raw, sv, [round(k * 1e6 / 1200) for k in range(n)]), False)

    # 1991 BINARY, time stamps only (nrates = 0). Raw -1 is avoided: comtrade 0.2.0 reads
    # 0xFFFF as "missing" in 1991 BINARY files.
    n = 16
    an = [analog_ch(1, "IB", "B", "A", "0.01", "0", "-32767", "32767")]
    raw = [raw_values(rng, n, -32767, 32767, avoid=(-1,))]
    stamps = [k * 250 + (k % 3) for k in range(n)]
    save("py1991b",
         cfg_text("1991", an, [], "50", [("0", n)], "12/31/98,23:59:59.999000",
                  "01/01/99,00:00:00.000500", "BINARY", nrates_zero=True),
         binary_dat(raw, [], stamps, "h", -32768), True)

    # 1999 ASCII, LF line ends: secondary values (PS = S), a blank b, a missing 99999.
    n = 30
    an = [analog_ch(1, "IA SEC", "A", "A", "0.001", "", "-99999", "99998", "1200", "5", "S"),
          analog_ch(2, "VAB", "AB", "V", "0.01", "1.5", "-99999", "99998", "4000", "1", "P")]
    st = [status_ch(1, "Z1 TRIP", 0, "", "LINE"), status_ch(2, "BF", 1, "A", "LINE")]
    raw = [raw_values(rng, n, -99999, 99998) for _ in an]
    raw[0][7] = None
    sv = status_values(len(st), n)
    save("py1999a",
         cfg_text("1999", an, st, "50", [("2000", n)], "13/07/1999,10:20:30.5",
                  "13/07/1999,10:20:30.51", "ASCII", nl="\n"),
         ascii_dat(raw, sv, [k * 500 for k in range(n)], nl="\n", missing="99999"), False)

    # 1999 BINARY: two sampling rates, a missing 0x8000 value, missing time stamps.
    n = 40
    an = [analog_ch(1, "VA", "A", "kV", "0.0125", "-0.5", "-32767", "32767"),
          analog_ch(2, "VB", "B", "kV", "0.0125", "0.5", "-32767", "32767"),
          analog_ch(3, "VC", "C", "kV", "0.0125", "0", "-32767", "32767")]
    st = [status_ch(1, "PSB", 0, "", "")]
    raw = [raw_values(rng, n, -32767, 32767) for _ in an]
    raw[1][20] = None
    sv = status_values(len(st), n)
    save("py1999b",
         cfg_text("1999", an, st, "50", [("4000", 25), ("1000", n)], "01/02/2003,04:05:06.000007",
                  "01/02/2003,04:05:06.010007", "BINARY"),
         binary_dat(raw, sv, [None] * n, "h", -32768), True)

    # 2013 ASCII: real-valued data, time code and quality lines.
    n = 20
    an = [analog_ch(1, "IC", "C", "kA", "1", "0", "-5", "5")]
    st = [status_ch(1, "OST", 0, "", "")]
    vals = ["%.6g" % rng.uniform(-5, 5) for _ in range(n)]
    vals[3] = "1.25e-2"
    sv = status_values(len(st), n)
    rows = []
    for k in range(n):
        rows.append("%d,%d,%s,%d" % (k + 1, k * 100, vals[k], sv[0][k]))
    save("py2013a",
         cfg_text("2013", an, st, "50", [("10000", n)], "28/02/2024,23:59:59.999990",
                  "29/02/2024,00:00:00.000010", "ASCII", "1", ["+5h30,x", "B,1"]),
         "\r\n".join(rows) + "\r\n", False)

    # 2013 BINARY with 20 status channels (two 16-bit words).
    n = 12
    an = [analog_ch(1, "IA", "A", "A", "0.25", "10", "-32767", "32767")]
    st = [status_ch(d + 1, "D%02d" % (d + 1), d % 2, "", "") for d in range(20)]
    raw = [raw_values(rng, n, -32767, 32767)]
    sv = status_values(len(st), n)
    save("py2013b16",
         cfg_text("2013", an, st, "60", [("3840", n)], "01/01/2020,00:00:00.000000",
                  "01/01/2020,00:00:00.001000", "BINARY", "1", ["0,0", "0,0"]),
         binary_dat(raw, sv, [round(k * 1e6 / 3840) for k in range(n)], "h", -32768), True)

    # 2013 BINARY32, time stamps only, timemult 2.5.
    n = 15
    an = [analog_ch(1, "VA", "A", "V", "0.001", "0", "-2147483647", "2147483647", "400000", "110", "P"),
          analog_ch(2, "IA", "A", "A", "0.000001", "-0.5", "-2147483647", "2147483647", "2000", "1", "S")]
    raw = [raw_values(rng, n, -2147483647, 2147483647) for _ in an]
    raw[0][4] = None
    stamps = [k * 40 + (k % 2) for k in range(n)]
    save("py2013b32",
         cfg_text("2013", an, [], "50", [("0", n)], "15/06/2021,12:00:00.000000",
                  "15/06/2021,12:00:00.000100", "BINARY32", "2.5", ["-4,-4", "0,0"],
                  nrates_zero=True),
         binary_dat(raw, [], stamps, "i", -2147483648), True)

    # 2013 FLOAT32 with nanosecond time stamps in the .cfg (time base 1 ns), no rate.
    n = 10
    an = [analog_ch(1, "VA", "A", "kV", "2", "0.5", "-1e6", "1e6"),
          analog_ch(2, "VB", "B", "kV", "1", "0", "-1e6", "1e6")]
    fl = [[rng.uniform(-1e5, 1e5) for _ in range(n)] for _ in an]
    fl[1][2] = float("nan")
    stamps = [k * 125000 for k in range(n)]
    save("py2013f32",
         cfg_text("2013", an, [], "50", [("0", n)], "15/06/2021,12:00:00.000000001",
                  "15/06/2021,12:00:00.000500001", "FLOAT32", "1", ["0,0", "F,3"],
                  nrates_zero=True),
         binary_dat(fl, [], stamps, "f", float("nan")), True)

    # 2013 CFF files: ASCII, and BINARY32 with a byte count.
    n = 8
    an = [analog_ch(1, "IA", "A", "A", "0.5", "0", "-99999", "99998")]
    st = [status_ch(1, "TRIP", 0, "", "")]
    raw = [raw_values(rng, n, -99999, 99998)]
    sv = status_values(1, n)
    cfg = cfg_text("2013", an, st, "50", [("1000", n)], "01/01/2000,00:00:00.000000",
                   "01/01/2000,00:00:00.002000", "ASCII", "1", ["0,0", "0,0"])
    dat = ascii_dat(raw, sv, [k * 1000 for k in range(n)], missing="99999")
    with open(os.path.join(folder, "py2013cffa.cff"), "w", newline="") as f:
        f.write("--- file type: CFG ---\r\n" + cfg + "--- file type: INF ---\r\n"
                + "--- file type: HDR ---\r\nwritten by comtrade_check.py\r\n"
                + "--- file type: DAT ASCII ---\r\n" + dat)
    an = [analog_ch(1, "VA", "A", "V", "0.01", "0", "-2147483647", "2147483647")]
    raw = [raw_values(rng, n, -2147483647, 2147483647)]
    cfg = cfg_text("2013", an, st, "50", [("1000", n)], "01/01/2000,00:00:00.000000",
                   "01/01/2000,00:00:00.002000", "BINARY32", "1", ["0,0", "0,0"])
    dat = binary_dat(raw, sv, [k * 1000 for k in range(n)], "i", -2147483648)
    with open(os.path.join(folder, "py2013cffb.cff"), "wb") as f:
        f.write(("--- file type: CFG ---\r\n" + cfg
                 + "--- file type: DAT BINARY32: %d ---\r\n" % len(dat)).encode())
        f.write(dat)


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("read", "write", "probe"):
        sys.exit(__doc__)
    {"read": read, "write": write, "probe": probe}[sys.argv[1]](sys.argv[2])
