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
pub use crate::relay_columns::{push_relay_columns, DictText, TraceColumn};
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
    crate::relay_columns::table_of(trace_columns(tr))
}

/// [`trace_table`]'s columns, `side` dictionary-encoded.
pub fn trace_columns(tr: &Trace) -> Vec<(String, TraceColumn)> {
    let f = |g: &dyn Fn(usize) -> f64| Column::F64((0..tr.len()).map(g).collect());
    let columns = [
        ("t_s", Column::F64(tr.t.clone())),
        ("delta_deg", f(&|k| tr.delta[k].to_degrees())),
        ("omega_pu", f(&|k| tr.omega0 + tr.dw[k])),
        ("p_pu", Column::F64(tr.p.clone())),
        ("i_pu", f(&|k| tr.i[k].norm())),
        ("r_pu", f(&|k| tr.z_app(k).re)),
        ("x_pu", f(&|k| tr.z_app(k).im)),
        ("vi_r_pu", f(&|k| tr.z_vi[k].re)),
        ("vi_x_pu", f(&|k| tr.z_vi[k].im)),
        ("dv_pu", Column::F64(tr.dv.clone())),
        ("vb_re_pu", f(&|k| tr.v_b[k].re)),
        ("vb_im_pu", f(&|k| tr.v_b[k].im)),
        ("i_re_pu", f(&|k| tr.i[k].re)),
        ("i_im_pu", f(&|k| tr.i[k].im)),
        ("theta_g_rad", Column::F64(tr.theta_g.clone())),
        (
            "faulted",
            Column::Bool(tr.faulted.iter().map(|&b| Some(b)).collect()),
        ),
    ];
    let mut out: Vec<(String, TraceColumn)> = columns
        .into_iter()
        .map(|(n, c)| (n.to_string(), TraceColumn::Plain(c)))
        .collect();
    out.push((
        "side".into(),
        TraceColumn::Dict(DictText::from_keys(&sides(&tr.t), side_name)),
    ));
    out
}

/// What a row is at a switching instant: the trace holds two rows with the same time stamp,
/// the state just before the switching (`pre`) and just after it (`post`); every other row
/// is neither (an empty `side` cell). `df[df.side != "pre"]` (keeping empty cells) gives
/// strictly increasing times, as `np.interp` needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Pre,
    Post,
    Neither,
}

fn sides(t: &[f64]) -> Vec<Side> {
    let n = t.len();
    (0..n)
        .map(|k| {
            if k + 1 < n && t[k + 1] == t[k] {
                Side::Pre
            } else if k > 0 && t[k - 1] == t[k] {
                Side::Post
            } else {
                Side::Neither
            }
        })
        .collect()
}

fn side_name(s: &Side) -> String {
    match s {
        Side::Pre => "pre".into(),
        Side::Post => "post".into(),
        Side::Neither => String::new(),
    }
}

/// Whether each row is the one just before a switching (the `pre` rows of `side`).
pub fn pre_switching(t: &[f64]) -> Vec<bool> {
    sides(t).iter().map(|s| *s == Side::Pre).collect()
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
    crate::relay_columns::table_of(run_trace_columns(sc, r))
}

/// [`run_trace_table`]'s columns, the text ones dictionary-encoded (for the Python
/// package, which makes them DataFrame columns without a `String` per row).
pub fn run_trace_columns(sc: &Scenario, r: &RunResult) -> Vec<(String, TraceColumn)> {
    let tr = &r.trace;
    let mut t = trace_columns(tr);
    let pre = pre_switching(&tr.t);
    let z = match sc.fidelity {
        Fidelity::Emt => held_at(&r.relay.estimated, &tr.t, &pre),
        Fidelity::Phasor => (0..tr.len())
            .map(|k| impedance(tr.v_b[k], tr.i_line[k]))
            .collect(),
    };
    t.extend(crate::relay_columns::relay_columns(
        &tr.t,
        &pre,
        &z,
        &r.relay.events,
    ));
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
