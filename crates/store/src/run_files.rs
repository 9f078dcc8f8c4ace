//! A run's folder: the trace (`trace.csv`, `trace.parquet`), the three-phase waveforms
//! (`waveforms.parquet`, `waveforms.csv`), the relay's event logs (`events.csv`, one
//! `events_<scheme>.csv` per scheme when several are judged) and `summary.json`.
//!
//! [`write_run_data`] writes everything but the summary, which [`write_summary`] writes last,
//! after the figures: a folder with a `summary.json` is complete.

use std::path::Path;

use gfmswing_relay::{events_csv, held_at, impedance, phasors_to_samples};
use gfmswing_sim::Trace;
use gfmswing_study::run::{nominal_frame, RunResult};
use gfmswing_study::scenario::Scenario;
use gfmswing_study::table::{Column, Table};
use gfmswing_study::Fidelity;

use crate::events::write_scheme_events;
pub use crate::relay_columns::push_relay_columns;
pub use crate::table::write_table;
use crate::{atomic_write, ensure_dir, write_json, StoreError};

/// Three-phase waveforms at `samples_per_cycle`, rebuilt from the trace (linear interpolation
/// of the nominal-frame phasors between rows), as a table.
pub fn waveform_table(tr: &Trace, f_nominal_hz: f64, samples_per_cycle: u32) -> Table {
    let (v, i) = nominal_frame(tr);
    let rec = phasors_to_samples(&tr.t, &v, &i, f_nominal_hz, samples_per_cycle);
    let mut t = Table::default();
    t.push(
        "t_s",
        Column::F64((0..rec.len()).map(|k| rec.time(k)).collect()),
    );
    for (name, col) in [
        ("va_pu", &rec.va),
        ("vb_pu", &rec.vb),
        ("vc_pu", &rec.vc),
        ("ia_pu", &rec.ia),
        ("ib_pu", &rec.ib),
        ("ic_pu", &rec.ic),
    ] {
        t.push(name, Column::F64(col[..rec.len()].to_vec()));
    }
    t
}

/// The trace as a table (the columns of `trace.csv` and `trace.parquet`).
pub fn trace_table(tr: &Trace) -> Table {
    let f = |g: &dyn Fn(usize) -> f64| Column::F64((0..tr.len()).map(g).collect());
    let mut t = Table::default();
    t.push("t_s", Column::F64(tr.t.clone()));
    t.push("delta_deg", f(&|k| tr.delta[k].to_degrees()));
    t.push("omega_pu", f(&|k| tr.omega0 + tr.dw[k]));
    t.push("p_pu", Column::F64(tr.p.clone()));
    t.push("i_pu", f(&|k| tr.i[k].norm()));
    t.push("r_pu", f(&|k| tr.z_app(k).re));
    t.push("x_pu", f(&|k| tr.z_app(k).im));
    t.push("vi_r_pu", f(&|k| tr.z_vi[k].re));
    t.push("vi_x_pu", f(&|k| tr.z_vi[k].im));
    t.push("dv_pu", Column::F64(tr.dv.clone()));
    t.push("vb_re_pu", f(&|k| tr.v_b[k].re));
    t.push("vb_im_pu", f(&|k| tr.v_b[k].im));
    t.push("i_re_pu", f(&|k| tr.i[k].re));
    t.push("i_im_pu", f(&|k| tr.i[k].im));
    t.push("theta_g_rad", Column::F64(tr.theta_g.clone()));
    t.push(
        "faulted",
        Column::Bool(tr.faulted.iter().map(|&b| Some(b)).collect()),
    );
    t.push("side", Column::Text(switching_sides(&tr.t)));
    t
}

/// The `side` column: at a switching instant the trace holds two rows with the same time
/// stamp, the state just before the switching (`pre`) and just after it (`post`); every
/// other row is empty. `df[df.side != "pre"]` (keeping empty cells) gives strictly
/// increasing times, as `np.interp` needs.
pub fn switching_sides(t: &[f64]) -> Vec<String> {
    let n = t.len();
    (0..n)
        .map(|k| {
            if k + 1 < n && t[k + 1] == t[k] {
                "pre".to_string()
            } else if k > 0 && t[k - 1] == t[k] {
                "post".to_string()
            } else {
                String::new()
            }
        })
        .collect()
}

/// The trace of a finished run: [`trace_table`] and what the relay (its own scheme, the
/// first of `--scheme`) saw and did at each row — `relay_r_pu`, `relay_x_pu`: the impedance
/// it measured (the phasor path: V_B/I at the row; EMT: the DFT front end's latest
/// estimate, held between processing instants; empty where it has none); `relay_region`
/// (`OUT`, `MID`, `INN` or `none`), `relay_psb`, `relay_pickup` (zones picked up, `Z2;Z3`)
/// and `relay_trips` (elements tripped so far, `Z3;OST`): the state after every event
/// logged at or before the row's time (strictly before it on a `pre` row: the events at a
/// switching instant come from the row after the switching).
pub fn run_trace_table(sc: &Scenario, r: &RunResult) -> Table {
    let tr = &r.trace;
    let mut t = trace_table(tr);
    let pre: Vec<bool> = switching_sides(&tr.t).iter().map(|s| s == "pre").collect();
    let z = match sc.fidelity {
        Fidelity::Emt => held_at(&r.relay.estimated, &tr.t, &pre),
        Fidelity::Phasor => (0..tr.len())
            .map(|k| impedance(tr.v_b[k], tr.i_line[k]))
            .collect(),
    };
    push_relay_columns(&mut t, &tr.t, &pre, &z, &r.relay.events);
    t
}

/// Write a run's tables, waveforms, event logs and (if asked) COMTRADE record into `out`.
/// The summary comes last ([`write_summary`]).
pub fn write_run_data(sc: &Scenario, r: &RunResult, out: &Path) -> Result<(), StoreError> {
    ensure_dir(out)?;
    let o = &sc.outputs;
    write_table(out, "trace", &run_trace_table(sc, r), o.csv, o.parquet)?;
    if o.waveforms {
        let w = waveform_table(
            &r.trace,
            sc.relay.f_nominal_hz,
            o.waveform_samples_per_cycle,
        );
        write_table(out, "waveforms", &w, o.waveforms_csv, true)?;
    }
    atomic_write(
        &out.join("events.csv"),
        events_csv(&r.relay.events).as_bytes(),
    )?;
    write_scheme_events(
        out,
        &r.schemes
            .iter()
            .map(|s| (s.scheme, &s.relay))
            .collect::<Vec<_>>(),
    )?;
    if let Some(ex) = &sc.comtrade {
        crate::comtrade_io::write_run_record(sc, r, ex, out)?;
    }
    Ok(())
}

/// Every file [`write_run_data`] and [`write_summary`] may write (figures aside): what an
/// earlier run into the same folder may have left.
pub fn run_files() -> Vec<String> {
    let mut v: Vec<String> = [
        crate::folder::SUMMARY,
        "trace.csv",
        "trace.parquet",
        "waveforms.parquet",
        "waveforms.csv",
        "events.csv",
    ]
    .map(String::from)
    .to_vec();
    v.extend(
        gfmswing_relay::SchemeKind::ALL
            .iter()
            .map(|&k| crate::events::scheme_events_file(k)),
    );
    let stem = crate::comtrade_io::RECORD_STEM;
    v.extend([format!("{stem}.cfg"), format!("{stem}.dat")]);
    v
}

/// Write `summary.json`: the last file of a run.
pub fn write_summary(r: &RunResult, out: &Path) -> Result<(), StoreError> {
    write_json(&out.join("summary.json"), &r.summary)
}
