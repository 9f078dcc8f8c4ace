//! Network scenario files (issue 18): the shipped cases run; bad input names file, line,
//! field and the allowed values.

use std::path::{Path, PathBuf};

use gfmswing_study::network::{is_network_scenario, run_network, NetworkScenario};

fn cases() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/networks")
}

fn err(text: &str) -> String {
    NetworkScenario::from_text("s.toml", text, Some(&cases()), &[])
        .expect_err("must be refused")
        .to_string()
}

#[test]
fn the_shipped_network_cases_run() {
    for name in ["kundur-gfm-fault.toml", "ieee9-line-fault.toml"] {
        let p = cases().join(name);
        assert!(is_network_scenario(&std::fs::read_to_string(&p).unwrap()));
        let sc = NetworkScenario::load(&p, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let r = run_network(&sc).unwrap_or_else(|e| panic!("{name}: {e}"));
        let s = &r.summary;
        assert_eq!(s["kind"], "network");
        assert_eq!(s["stability"]["stable"], true, "{name}: {s}");
        assert!(s["stability"]["definition"]
            .as_str()
            .unwrap()
            .contains("180°"));
        let devs = s["stability"]["devices"].as_array().unwrap();
        assert_eq!(devs.len(), sc.devices.ids().len());
        println!(
            "{name}: {} rows, {} steps",
            s["rows"], s["solver"]["accepted_steps"]
        );
    }
    // The GFM of the Kundur case is the one at bus 2; the other three come from the DYR.
    let sc = NetworkScenario::load(&cases().join("kundur-gfm-fault.toml"), &[]).unwrap();
    assert_eq!(sc.devices.gfm.len(), 1);
    assert_eq!(sc.devices.sg.len(), 3);
    assert!(sc.devices.sg.iter().all(|s| s.id.bus != 2));
}

#[test]
fn a_sequentially_cleared_line_stays_open() {
    // After both ends open, the network is the one without line 8–9: the final bus voltages
    // differ from the pre-fault power flow's.
    let sc = NetworkScenario::load(&cases().join("ieee9-line-fault.toml"), &[]).unwrap();
    let r = run_network(&sc).unwrap();
    let nb = r.run.trace.buses.len();
    let last = r.run.trace.t.len() - 1;
    let moved = (0..nb)
        .map(|b| (r.run.trace.v[last * nb + b].norm() - r.powerflow.vm_pu[b]).abs())
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "{moved}");
}

#[test]
fn bad_network_scenarios_name_the_field() {
    let base = "[network]\nraw = 'kundur_v33.raw'\ndyr = 'kundur.dyr'\n";
    let e = err(&format!("{base}[[network.gfm]]\nbus = 5\n"));
    assert!(
        e.contains("network.gfm.0.bus") && e.contains("no generator 5:1"),
        "{e}"
    );
    assert!(e.contains("s.toml"), "{e}");
    let e = err(&format!(
        "{base}[[events]]\nkind = 'fault'\nt_s = 1\nbranch = {{ from = 1, to = 99 }}\n"
    ));
    assert!(
        e.contains("events.0.branch.from") && e.contains("no branch 1-99"),
        "{e}"
    );
    let e = err(&format!(
        "{base}[[events]]\nkind = 'fault'\nt_s = 1\nbus = 7\nbranch = {{ from = 7, to = 8 }}\n"
    ));
    assert!(e.contains("both bus and branch"), "{e}");
    let e = err(&format!(
        "{base}[[events]]\nkind = 'fault'\nt_s = 1\nbus = 700\n"
    ));
    assert!(e.contains("no bus 700"), "{e}");
    let e = err(&format!("{base}zip.p_z = 1\n"));
    assert!(
        e.contains("network.zip.p_z") && e.contains("only to network.load_model"),
        "{e}"
    );
    let e = err(&format!("{base}load_model = 'zip'\nzip.p_z = 1\n"));
    assert!(
        e.contains("network.zip.p_i") && e.contains("give all of"),
        "{e}"
    );
    let e = err(&format!(
        "{base}load_model = 'zip'\nzip.q_z = 0.5\nzip.q_i = 0.5\nzip.q_p = 0.5\n"
    ));
    assert!(
        e.contains("network.zip.q_p") && e.contains("sum to 1.5"),
        "{e}"
    );
    let e = err(&format!("{base}load_model = 'zip'\nzip.v_break_pu = 0\n"));
    assert!(e.contains("network.zip.v_break_pu"), "{e}");
    let e = err(&format!("fidelity = 'emt'\n{base}"));
    assert!(e.contains("fidelity") && e.contains("networks"), "{e}");
    let e = err(&format!(
        "{base}[[network.gfm]]\nbus = 2\ncontrols.p0_pu = 0.3\n"
    ));
    assert!(e.contains("network.gfm.0.controls.p0_pu"), "{e}");
    let e = err(&format!(
        "{base}[[network.gfm]]\nbus = 2\nlimiter.i_th_pu = 2\nlimiter.i_max_pu = 1.5\n"
    ));
    assert!(e.contains("network.gfm.0.limiter.i_max_pu"), "{e}");
    let e = err(&format!(
        "{base}[[network.sg]]\nbus = 1\nh_s = 5\n[[network.gfm]]\nbus = 1\n"
    ));
    assert!(e.contains("already has a model"), "{e}");
    let e = err(&format!("{base}[[network.gfm]]\nbus = 2\nbogus = 1\n"));
    assert!(e.contains("bogus"), "{e}");
    let e = err("[network]\ndyr = 'kundur.dyr'\n");
    assert!(e.contains("network.raw"), "{e}");
    let e = err("[network]\nraw = 'no-such.raw'\n");
    assert!(e.contains("no-such.raw"), "{e}");
    let e = err(&format!("{base}[[events]]\nkind = 'fault'\nt_s = 1\nbranch = {{ from = 7, to = 8 }}\nopen_from_s = 0.5\n"));
    assert!(
        e.contains("events.0.open_from_s") && e.contains("before the fault"),
        "{e}"
    );
    // Events the engine cannot model, named where they are written (the engine's own
    // messages had no file, line or field).
    for (ev, field, needle) in [
        (
            "kind = 'phase_jump'\nt_s = 1\nbus = 1\nid = '1'\njump_rad = 0.3\n",
            "events.0.bus",
            "is a machine",
        ),
        (
            "kind = 'voltage_step'\nt_s = 1\nbus = 1\nid = '1'\ndv_pu = 0.1\n",
            "events.0.bus",
            "not an infinite bus",
        ),
        (
            "kind = 'fault'\nt_s = 1\nbranch = { from = 1, to = 5 }\nduration_s = 0.1\n",
            "events.0.branch.from",
            "is a transformer",
        ),
        (
            "kind = 'fault'\nt_s = 1\nbranch = { from = 7, to = 8 }\nm = 1e-300\nduration_s = 0.1\n",
            "events.0.m",
            "[0.0001, 0.9999]",
        ),
        (
            "kind = 'fault'\nt_s = 1\nbranch = { from = 7, to = 8 }\n\
             [[events]]\nkind = 'fault'\nt_s = 1.2\nbranch = { from = 7, to = 8 }\nm = 0.3\nduration_s = 0.1\n",
            "events.1.t_s",
            "already has a fault from t = 1 s (events.0)",
        ),
    ] {
        let e = err(&format!("{base}[[events]]\n{ev}"));
        assert!(
            e.contains("s.toml:") && e.contains(&format!("`{field}`")) && e.contains(needle),
            "{ev}: {e}"
        );
    }
    // After the first fault is cleared, the branch may fault again.
    NetworkScenario::from_text(
        "s.toml",
        &format!(
            "{base}[[events]]\nkind = 'fault'\nt_s = 1\nbranch = {{ from = 7, to = 8 }}\nduration_s = 0.1\n\
             [[events]]\nkind = 'fault'\nt_s = 1.2\nbranch = {{ from = 7, to = 8 }}\nduration_s = 0.1\n"
        ),
        Some(&cases()),
        &[],
    )
    .expect("sequential faults on one branch");
    // An entry left out by network.gfm_count is still checked.
    let e = err(&format!(
        "{base}gfm_count = 1\n[[network.gfm]]\nbus = 2\n[[network.gfm]]\nbus = 99\n"
    ));
    assert!(
        e.contains("s.toml:") && e.contains("network.gfm.1.bus") && e.contains("no generator 99:1"),
        "{e}"
    );
    // A power-flow tolerance below what f64 mismatches can reach was accepted, then the
    // power flow could not converge (exit 1).
    let e = err(&format!("{base}powerflow.tolerance_pu = 1e-300\n"));
    assert!(
        e.contains("network.powerflow.tolerance_pu") && e.contains("[0.0000000000001, 0.001]"),
        "{e}"
    );
    // An event at or after the end never happens: refused (it used to run without it).
    for t in ["10", "12.5"] {
        let e = err(&format!(
            "{base}[solver]\nt_end_s = 10\n[[events]]\nkind = 'fault'\nt_s = {t}\nbus = 7\nduration_s = 0.1\n"
        ));
        assert!(
            e.contains("s.toml")
                && e.contains("events.0.t_s")
                && e.contains("not before the end of the run")
                && e.contains("[0, 10) s"),
            "{e}"
        );
    }
}

#[test]
fn generators_without_a_model_are_named_or_get_the_default_machine() {
    let text = "[network]\nraw = 'kundur_v33.raw'\n";
    let sc = NetworkScenario::from_text("s.toml", text, Some(&cases()), &[]).unwrap();
    let e = run_network(&sc).unwrap_err().to_string();
    assert!(
        e.contains("has no dynamic model") && e.contains("default_machine"),
        "{e}"
    );
    let text =
        "[network]\nraw = 'kundur_v33.raw'\ndefault_machine = 'classical'\n[solver]\nt_end_s = 2\n";
    let sc = NetworkScenario::from_text("s.toml", text, Some(&cases()), &[]).unwrap();
    assert_eq!(sc.devices.sg.len(), 4);
    assert!(run_network(&sc).is_ok());
}

#[test]
fn a_gfm_can_be_added_at_a_bus_without_a_generator() {
    // 100 MW from a new GFM at load bus 7 of Kundur's system.
    let base = "[network]\nraw = 'kundur_v33.raw'\ndyr = 'kundur.dyr'\n[solver]\nt_end_s = 3\n";
    let added = format!("{base}[[network.gfm]]\nbus = 7\nid = 'G'\np_mw = 100\nmbase_mva = 200\n");
    let a = NetworkScenario::from_text("s.toml", &added, Some(&cases()), &[]).unwrap();
    let b = NetworkScenario::from_text("s.toml", base, Some(&cases()), &[]).unwrap();
    assert_eq!(a.network.generators.len(), b.network.generators.len() + 1);
    let ra = run_network(&a).unwrap();
    let rb = run_network(&b).unwrap();
    // The four machines give 100 MW less, minus the change of the losses (area 1 now
    // exports more): Σ P_b − Σ P_a = 100 − Δlosses.
    type R = gfmswing_study::network::NetworkRunResult;
    let four = |r: &R| r.powerflow.gen_p_pu[..4].iter().sum::<f64>();
    let losses = |r: &R| {
        r.powerflow
            .flow_from_pu
            .iter()
            .zip(&r.powerflow.flow_to_pu)
            .map(|(f, t)| (f + t).re)
            .sum::<f64>()
    };
    let sb = b.network.sbase_mva;
    let dp = (four(&rb) - four(&ra)) * sb;
    let dl = (losses(&ra) - losses(&rb)) * sb;
    println!("the machines give {dp:.3} MW less; the losses change by {dl:.3} MW");
    assert!((dp - (100.0 - dl)).abs() < 1e-6, "{dp} vs 100 − {dl}");
    assert!((ra.powerflow.gen_p_pu[4] * a.network.sbase_mva - 100.0).abs() < 1e-9);
    assert_eq!(ra.summary["stability"]["stable"], true);
    let e = err(&format!("{base}[[network.gfm]]\nbus = 2\np_mw = 100\n"));
    assert!(
        e.contains("network.gfm.0.p_mw") && e.contains("exists"),
        "{e}"
    );
    let e = err(&format!(
        "{base}[[network.gfm]]\nbus = 7\nid = 'G'\np_mw = 100\n"
    ));
    assert!(e.contains("network.gfm.0.mbase_mva"), "{e}");
}

#[test]
fn zip_loads_run_through_the_scenario_and_change_the_swing() {
    let base = "[network]\nraw = 'kundur_v33.raw'\ndyr = 'kundur.dyr'\n";
    let ev = "[solver]\nt_end_s = 2.0\n[[events]]\nkind = 'fault'\nbus = 8\nt_s = 0.2\nduration_s = 0.1\n";
    let run = |extra: &str| {
        let sc = NetworkScenario::from_text(
            "s.toml",
            &format!("{base}{extra}{ev}"),
            Some(&cases()),
            &[],
        )
        .unwrap_or_else(|e| panic!("{e}"));
        run_network(&sc).unwrap_or_else(|e| panic!("{e}"))
    };
    let z = run("");
    let p = run("load_model = 'zip'\nzip.p_z = 0\nzip.p_i = 0\nzip.p_p = 1\nzip.q_z = 0\nzip.q_i = 0\nzip.q_p = 1\n");
    assert_eq!(
        z.summary["network"]["load_model"]["kind"],
        "constant_impedance"
    );
    assert_eq!(p.summary["network"]["load_model"]["kind"], "zip");
    assert_eq!(p.summary["network"]["load_model"]["v_break_pu"], 0.7);
    let gap = z
        .run
        .trace
        .delta_rad
        .iter()
        .zip(&p.run.trace.delta_rad)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap > 1e-3, "constant power vs impedance: {gap:e} rad");
    // Kundur's RAW loads are all PL/QL: zip without fractions is constant power too.
    let own = run("load_model = 'zip'\n");
    assert_eq!(own.run.trace.delta_rad, p.run.trace.delta_rad);
}

#[test]
fn an_inline_network_takes_the_scenario_keys_of_network() {
    // The scenario's own keys under [network] (infinite, f_nominal_hz, default_classical,
    // zip) sit beside the inline tables: a GFM against an infinite bus over a line.
    let text = "\
[network]
f_nominal_hz = 50.0
load_model = 'zip'
zip.v_break_pu = 0.6
[[network.bus]]
number = 1
type = 'pv'
[[network.bus]]
number = 2
type = 'slack'
[[network.bus]]
number = 3
[[network.load]]
bus = 3
p_mw = 20.0
[[network.gen]]
bus = 1
p_mw = 50.0
[[network.gen]]
bus = 2
[[network.branch]]
from = 1
to = 3
x_pu = 0.1
[[network.branch]]
from = 3
to = 2
x_pu = 0.2
[[network.gfm]]
bus = 1
mbase_mva = 100.0
[[network.infinite]]
bus = 2
[solver]
t_end_s = 1.0
[[events]]
kind = 'phase_jump'
bus = 2
t_s = 0.2
jump_rad = 0.2
";
    let sc =
        NetworkScenario::from_text("s.toml", text, None, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sc.f_nominal_hz, 50.0);
    let r = run_network(&sc).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.summary["stability"]["reference"], "infinite bus 2:1");
    assert_eq!(r.summary["network"]["load_model"]["kind"], "zip");
    assert!(r.run.stability.lost_at_s.iter().all(Option::is_none));
}

#[test]
fn relays_at_every_line_end_clear_a_line_fault_through_the_scenario() {
    let text = "\
relays = 'all_lines'
[network]
raw = 'kundur_v33.raw'
dyr = 'kundur.dyr'
[solver]
t_end_s = 2.0
[relay]
trips_breaker = true
[[relay_overrides]]
from = 9
to = 8
ckt = '2'
trips_breaker = false
z1_pu = 0.05
delta_t_psb_s = 0.045
[[events]]
kind = 'fault'
branch = { from = 7, to = 8, ckt = '1' }
m = 0.3
t_s = 0.2
";
    let sc = NetworkScenario::from_text("s.toml", text, Some(&cases()), &[])
        .unwrap_or_else(|e| panic!("{e}"));
    let plan = sc.relays.as_ref().unwrap();
    assert_eq!(plan.entries.len(), 16);
    assert_eq!(plan.base.f_nominal_hz, 60.0, "the network's frequency");
    // The listed relay sits at bus 9 on branch 8-9 '2' (its to end) and replaces that end's.
    let e = plan.entries.iter().find(|e| e.at.id() == "9-8#2").unwrap();
    assert!(!e.trips_breaker);
    assert_eq!(e.overrides, [("z1_pu", 0.05)]);
    assert_eq!(e.delta_t_psb_s, Some(0.045));
    let r = run_network(&sc).unwrap_or_else(|e| panic!("{e}"));
    let relays = r.summary["relays"].as_array().unwrap();
    assert_eq!(relays.len(), 16);
    // The fault's window ends when both its line's breakers are open; nothing lost
    // synchronism, so there is no electrical centre; every relay did the right thing.
    assert_eq!(r.summary["fault_windows"][0]["end_s"], 0.25);
    assert_eq!(r.summary["electrical_centre"].as_array().unwrap().len(), 0);
    for j in relays {
        let id = j["id"].as_str().unwrap();
        assert_eq!(j["verdict"], "correct", "{id}: {j}");
        if id == "7-8#1" || id == "8-7#1" {
            assert_eq!(j["breaker_open_s"], 0.25, "{id}");
            assert_eq!(j["zone_trips"][0], "Z1", "{id}");
        } else {
            assert!(j["breaker_open_s"].is_null(), "{id}: {j}");
        }
    }
    let built = &r
        .relays
        .iter()
        .find(|x| x.report.id == "9-8#2")
        .unwrap()
        .built;
    assert_eq!(built.relay.settings.zones[0].reach_pu, 0.05);
    assert!(built
        .set_by
        .iter()
        .any(|u| u.setting == "zones.Z1.reach_pu" && u.rule.starts_with("given")));
    // ΔT_PSB: given for that relay (0.045 s = 2.7 cycles at 60 Hz), by rule for the others,
    // recorded for relays.json (`set_by`).
    assert!((built.relay.settings.psb_delta_t_cycles - 2.7).abs() < 1e-12);
    let timer = |b: &gfmswing_study::netrelays::BuiltRelay| {
        b.set_by
            .iter()
            .find(|u| u.setting == "psb.delta_t_s")
            .cloned()
            .unwrap()
    };
    assert_eq!(timer(built).rule, "given ([[relays]])");
    assert_eq!(timer(built).value, 0.045);
    let other = &r
        .relays
        .iter()
        .find(|x| x.report.id == "7-8#1")
        .unwrap()
        .built;
    let t = timer(other);
    assert!(
        t.rule.contains("δ_MID − δ_OUT") && t.value >= 1.0 / 60.0,
        "{t:?}"
    );
    assert!((other.relay.settings.psb_delta_t_s() - t.value).abs() < 1e-15);
}

#[test]
fn bad_relay_fields_name_the_field() {
    let base = "[network]\nraw = 'kundur_v33.raw'\ndyr = 'kundur.dyr'\n";
    let e = err(&format!(
        "relays = 'all_lines'\n{base}[relay]\nf_nominal_hz = 50\n"
    ));
    assert!(e.contains("relay.f_nominal_hz") && e.contains("60"), "{e}");
    let e = err(&format!("{base}[relay]\ntrips_breaker = true\n"));
    assert!(
        e.contains("relay.trips_breaker") && e.contains("places no relay"),
        "{e}"
    );
    let e = err(&format!("{base}[[relays]]\nfrom = 7\nto = 9\n"));
    assert!(
        e.contains("relays.0.from") && e.contains("no branch 7-9"),
        "{e}"
    );
    let e = err(&format!("relays = 'some'\n{base}"));
    assert!(e.contains("relays") && e.contains("all_lines"), "{e}");
    let e = err(&format!(
        "{base}[[relays]]\nfrom = 7\nto = 8\n[[relays]]\nfrom = 7\nto = 8\n"
    ));
    assert!(e.contains("relays.1.from") && e.contains("twice"), "{e}");
    let e = err(&format!(
        "relays = 'all_lines'\n{base}[[relay_overrides]]\nfrom = 1\nto = 5\n"
    ));
    assert!(
        e.contains("relay_overrides.0.from") && e.contains("places no relay 1-5#1"),
        "{e}"
    );
    let e = err(&format!("{base}[[relay_overrides]]\nfrom = 7\nto = 8\n"));
    assert!(e.contains("relay_overrides.0.from"), "{e}");
}

#[test]
fn default_machines_can_take_a_base_from_their_dispatch() {
    // MATPOWER's case39 gives every generator 100 MVA; gen 39 dispatches 1000 MW + j78.4674
    // Mvar, so on "dispatch" its base is |S|/0.8 = 1003.0741/0.8 = 1253.8426 MVA.
    let text = |rule: &str| {
        format!(
            "[network]\nmatpower = 'case39.m'\ndefault_machine = 'classical'\n\
             default_classical.mbase = '{rule}'\n"
        )
    };
    let base = |rule: &str| {
        let sc = NetworkScenario::from_text("s.toml", &text(rule), Some(&cases()), &[])
            .unwrap_or_else(|e| panic!("{e}"));
        let g = sc
            .devices
            .sg
            .iter()
            .find(|g| g.id.bus == 39)
            .unwrap()
            .mbase_mva;
        g
    };
    assert_eq!(base("file"), 100.0);
    assert!(
        (base("dispatch") - 1_253.842_6).abs() < 1e-3,
        "{}",
        base("dispatch")
    );
}

#[test]
fn the_shipped_ieee39_case_with_gfms_and_relays_clears_its_line_fault_selectively() {
    let sc = NetworkScenario::load(
        &cases().join("ieee39-gfm-relays.toml"),
        &[("solver.t_end_s".into(), "3".into())],
    )
    .unwrap();
    let r = run_network(&sc).unwrap();
    assert_eq!(r.relays.len(), 68);
    for x in &r.relays {
        assert_eq!(x.verdict.as_str(), "correct", "{}", x.report.id);
        let own = x.report.id == "16-17#1" || x.report.id == "17-16#1";
        assert_eq!(x.report.breaker_open_s.is_some(), own, "{}", x.report.id);
    }
    assert!(r.run.stability.lost_at_s.iter().all(Option::is_none));
}

/// `[[network.layout]]` places buses for the one-line diagram; `network.gfm_count` takes the
/// first k GFM entries; bad entries name their field.
#[test]
fn bus_coordinates_and_gfm_count_are_read_and_checked() {
    let head = "[network]\nraw = \"kundur_v33.raw\"\ndyr = \"kundur.dyr\"\n";
    let gfms = "[[network.gfm]]\nbus = 2\n[[network.gfm]]\nbus = 4\n";
    let layout = "[[network.layout]]\nbus = 7\nx = 0.0\ny = 1.5\n[[network.layout]]\nbus = 8\nx = 2.0\ny = -1.0\n";
    let sc = NetworkScenario::from_text(
        "s.toml",
        &format!("{head}{gfms}{layout}"),
        Some(&cases()),
        &[],
    )
    .unwrap();
    let c = sc.coords.expect("coordinates");
    assert_eq!(c.len(), 2);
    assert_eq!(c[&7], (0.0, 1.5));
    assert_eq!(c[&8], (2.0, -1.0));
    assert_eq!(sc.devices.gfm.len(), 2);
    let one = NetworkScenario::from_text(
        "s.toml",
        &format!("{head}gfm_count = 1\n{gfms}"),
        Some(&cases()),
        &[],
    )
    .unwrap();
    assert_eq!(one.devices.gfm.len(), 1);
    assert_eq!(one.devices.gfm[0].id.bus, 2);
    assert!(one.coords.is_none());
    let e = err(&format!("{head}gfm_count = 3\n{gfms}"));
    assert!(
        e.contains("network.gfm_count") && e.contains("[0, 2]"),
        "{e}"
    );
    let e = err(&format!("{head}[[network.layout]]\nbus = 7\nx = 0\ny = 0\n[[network.layout]]\nbus = 99\nx = 0\ny = 0\n"));
    assert!(
        e.contains("network.layout.1.bus") && e.contains("no bus 99"),
        "{e}"
    );
    let e = err(&format!("{head}[[network.layout]]\nbus = 7\nx = 0\ny = 0\n[[network.layout]]\nbus = 7\nx = 1\ny = 0\n"));
    assert!(
        e.contains("network.layout.1.bus") && e.contains("placed twice"),
        "{e}"
    );
}

/// docs/network-relays.md §7: a bolted fault *at* bus 16 of the shipped IEEE 39 case. With
/// V = 0 at their bus, self-polarised relays see Z = 0, on every mho circle through the
/// origin: the five relays at bus 16, which all look away from the fault into their lines,
/// tripped in zone 1. Memory-polarised (the network default), none of them trips; the
/// relays at the lines' far ends see the fault forward, beyond their zone 1, and clear it
/// in zone 2.
#[test]
fn a_bolted_fault_at_a_bus_trips_no_relay_there_looking_away_from_it() {
    let text = std::fs::read_to_string(cases().join("ieee39-gfm-relays.toml")).unwrap();
    let head = text.split("[[events]]").next().unwrap();
    let run = |polarisation: &str| {
        let text = format!(
            "{}\npolarisation = '{polarisation}'\n{}[[events]]\nkind = 'fault'\nbus = 16\nt_s = 0.25\n",
            head.split("[solver]").next().unwrap(),
            "[solver]\nt_end_s = 1.5\n"
        );
        let sc = NetworkScenario::from_text("bus16.toml", &text, Some(&cases()), &[])
            .unwrap_or_else(|e| panic!("{e}"));
        run_network(&sc).unwrap_or_else(|e| panic!("{e}"))
    };
    let at_16 = |id: &str| id.starts_with("16-");
    let r = run("memory");
    assert_eq!(r.relays.iter().filter(|x| at_16(&x.report.id)).count(), 5);
    for x in &r.relays {
        let id = &x.report.id;
        let trips = &x.report.outcome.zone_trips;
        if at_16(id) {
            assert!(trips.is_empty(), "{id}: {:?}", x.report.outcome.events);
        } else {
            assert!(
                !trips.contains(&gfmswing_relay::ZoneId::Z1),
                "{id}: {trips:?}"
            );
        }
    }
    // The far ends of bus 16's lines clear the fault in zone 2 (its 0.5-s delay).
    let far: Vec<_> = r
        .relays
        .iter()
        .filter(|x| x.report.at.remote() == 16)
        .collect();
    assert_eq!(far.len(), 5);
    for x in far {
        assert_eq!(
            x.report.outcome.zone_trips.first(),
            Some(&gfmswing_relay::ZoneId::Z2),
            "{}",
            x.report.id
        );
        assert!(
            (x.report.outcome.first_trip_s.unwrap() - 0.75).abs() < 1e-9,
            "{}",
            x.report.id
        );
    }
    // Self-polarised, as before: all five at bus 16 trip in zone 1 at the fault's instant.
    let r = run("self");
    for x in r.relays.iter().filter(|x| at_16(&x.report.id)) {
        assert_eq!(
            x.report.outcome.zone_trips.first(),
            Some(&gfmswing_relay::ZoneId::Z1),
            "{}",
            x.report.id
        );
        assert_eq!(x.report.outcome.first_trip_s, Some(0.25), "{}", x.report.id);
    }
}

/// Every generator of IEEE 39 a GFM under d-priority saturation, a fault inside line 21–22
/// cleared after 0.15 s: at t ≈ 1.14 s Newton's method on the coupled limited currents,
/// started where the previous solution was, stalls at a kink of a limiter (no step decreases
/// the residual) and Gauss–Seidel does not converge either. Newton started where the sweeps
/// ended, or from no current, finds a solution (its residual within Newton's tolerance), and
/// the run ends (before, it stopped with an error).
#[test]
fn a_current_solve_stalled_at_a_limiter_kink_is_restarted_and_the_run_ends() {
    let mut set: Vec<(String, String)> = [
        ("network.gfm_count", "10"),
        ("events.0.branch.from", "21"),
        ("events.0.branch.to", "22"),
        ("relay.breaker_time_s", "0.15"),
        ("solver.t_end_s", "1.5"),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    for k in 0..10 {
        set.push((format!("network.gfm.{k}.limiter.kind"), "\"sat_d\"".into()));
    }
    let sc = NetworkScenario::load(&cases().join("ieee39-gfm-study.toml"), &set).unwrap();
    let r = gfmswing_study::network::run_network_with(&sc, false).expect("the run ends");
    assert!(
        r.run.stability.lost_at_s.iter().all(Option::is_none),
        "a stable swing: {:?}",
        r.run.stability
    );
    assert!(r.run.trace.t.last().is_some_and(|t| (t - 1.5).abs() < 1e-9));
}

/// A run whose rows and relay measurements would not fit the trace's memory limit
/// (`GFMSWING_MAX_TRACE_MB`, 2 GB by default) is refused with exit 2 before it starts: Kundur
/// with relays for 100 000 s would grow past 50 GB. The same case for 20 s loads.
#[test]
fn a_network_run_too_long_for_its_memory_is_refused() {
    let f = cases().join("kundur-gfm-relays.toml");
    let o = [("solver.t_end_s".to_string(), "100000".to_string())];
    let Err(e) = NetworkScenario::load(&f, &o) else {
        panic!("100 000 s with relays: loaded");
    };
    assert_eq!(e.exit_code(), 2, "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("`solver.t_end_s`") && msg.contains("GFMSWING_MAX_TRACE_MB"),
        "{msg}"
    );
    NetworkScenario::load(&f, &[]).expect("the shipped case loads");
}

/// A DYR `GENCLS` record with H = 0 is PSS/E's infinite bus: the study makes its generator
/// an infinite bus behind its ZSORCE (the engine refused it as a machine with H = 0, without
/// naming the file).
#[test]
fn a_gencls_with_zero_inertia_is_an_infinite_bus() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(cases().join("kundur_v33.raw"), dir.path().join("k.raw")).unwrap();
    let dyr = std::fs::read_to_string(cases().join("kundur.dyr")).unwrap();
    let zero = dyr.replacen("1 'GENCLS' 1 6.5 4.0 /", "1 'GENCLS' 1 0.0 4.0 /", 1);
    assert_ne!(zero, dyr);
    std::fs::write(dir.path().join("k.dyr"), zero).unwrap();
    let text = "[network]\nraw = 'k.raw'\ndyr = 'k.dyr'\n[solver]\nt_end_s = 2\n\
                [[events]]\nkind = 'fault'\nt_s = 0.5\nbus = 7\nduration_s = 0.05\n";
    let sc = NetworkScenario::from_text("s.toml", text, Some(dir.path()), &[]).unwrap();
    assert_eq!(sc.devices.infinite.len(), 1);
    assert_eq!(sc.devices.infinite[0].id.bus, 1);
    assert_eq!(sc.devices.sg.len(), 3);
    // Behind ZSORCE (0.0025 + j0.3 on 900 MVA) on the 100-MVA system base.
    let z = sc.devices.infinite[0].z_pu;
    assert!(
        (z.re - 0.0025 / 9.0).abs() < 1e-15 && (z.im - 0.3 / 9.0).abs() < 1e-15,
        "{z}"
    );
    let r = run_network(&sc).unwrap();
    assert_eq!(r.summary["stability"]["stable"], true, "{}", r.summary);
}

/// A machine whose own mode is far too fast for the run (a typo'd inertia) stops the
/// integration; the failure is blamed on that machine's parameter where it was given — its
/// DYR record (file, line, `H`) or the scenario field — with exit 2 and the inertia the run
/// could integrate.
#[test]
fn a_machine_too_fast_to_integrate_is_named_where_its_inertia_was_given() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        cases().join("ieee9_v33.raw"),
        dir.path().join("ieee9_v33.raw"),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("ieee9.dyr"),
        "1 'GENCLS' 1 9.55 8.0 /\n2 'GENCLS' 1 1e-12 5.0 /\n3 'GENCLS' 1 2.35 2.0 /\n",
    )
    .unwrap();
    let text = std::fs::read_to_string(cases().join("ieee9-line-fault.toml")).unwrap();
    let sc = NetworkScenario::from_text("s.toml", &text, Some(dir.path()), &[]).unwrap();
    let e = run_network(&sc).expect_err("H = 1e-12 s cannot be integrated");
    let m = e.to_string();
    assert_eq!(e.exit_code(), 2, "{m}");
    assert!(m.contains("ieee9.dyr:2") && m.contains("`H`"), "{m}");
    assert!(
        m.contains("classical machine 2") && m.contains("H ≥"),
        "{m}"
    );
    // The same machine through the scenario's own entry: named by its field.
    let entry = format!("{text}\n[[network.sg]]\nbus = 3\nid = \"1\"\nh_s = 1e-12\nd_pu = 0.0\n");
    std::fs::write(
        dir.path().join("ieee9.dyr"),
        "1 'GENCLS' 1 9.55 8.0 /\n2 'GENCLS' 1 3.33 5.0 /\n",
    )
    .unwrap();
    let sc = NetworkScenario::from_text("s.toml", &entry, Some(dir.path()), &[]).unwrap();
    let e = run_network(&sc).expect_err("H = 1e-12 s cannot be integrated");
    let m = e.to_string();
    assert_eq!(e.exit_code(), 2, "{m}");
    assert!(m.contains("network.sg.0.h_s"), "{m}");
    // A GFM with a tiny inertia: its APCL root 1/(2·H·D_p).
    let text = std::fs::read_to_string(cases().join("kundur-gfm-fault.toml")).unwrap();
    let gfm = text.replace(
        "mbase_mva = 900.0",
        "mbase_mva = 900.0\ncontrols.h_s = 1e-9",
    );
    let sc = NetworkScenario::from_text("s.toml", &gfm, Some(&cases()), &[]).unwrap();
    let e = run_network(&sc).expect_err("H = 1e-9 s cannot be integrated");
    let m = e.to_string();
    assert_eq!(e.exit_code(), 2, "{m}");
    assert!(m.contains("network.gfm.0.controls.h_s"), "{m}");
}

/// A network run reports its simulated time as progress (one stage of 1 000 steps, all of
/// them by the end), and reporting it changes nothing: the rows and the relays' events are
/// those of the run without it, with relays and without.
#[test]
fn a_network_run_reports_its_progress_and_is_the_same_run() {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::Mutex;
    #[derive(Default)]
    struct Count {
        total: AtomicU64,
        done: AtomicU64,
        stages: Mutex<Vec<String>>,
    }
    impl gfmswing_study::Progress for Count {
        fn start(&self, stage: &str, total: u64, _: u64) {
            self.total.store(total, Ordering::SeqCst);
            self.stages.lock().unwrap().push(stage.to_string());
        }
        fn advance(&self, n: u64) {
            self.done.fetch_add(n, Ordering::SeqCst);
        }
        fn finish(&self) {}
    }
    for name in ["kundur-gfm-fault.toml", "kundur-gfm-relays.toml"] {
        let sc = NetworkScenario::load(&cases().join(name), &[]).unwrap();
        let count = Count::default();
        let with = gfmswing_study::network::run_network_progress(&sc, true, &count).unwrap();
        let without = run_network(&sc).unwrap();
        assert_eq!(count.total.load(Ordering::SeqCst), 1000, "{name}");
        assert_eq!(count.done.load(Ordering::SeqCst), 1000, "{name}");
        assert_eq!(
            count.stages.lock().unwrap().as_slice(),
            std::slice::from_ref(&sc.name)
        );
        let (a, b) = (&with.run.trace, &without.run.trace);
        assert!(
            a.t == b.t && a.delta_rad == b.delta_rad && a.v == b.v,
            "{name}"
        );
        let ev = |r: &gfmswing_study::network::NetworkRunResult| -> Vec<String> {
            r.relays
                .iter()
                .flat_map(|x| x.report.outcome.events.iter().map(|e| format!("{e:?}")))
                .collect()
        };
        assert_eq!(ev(&with), ev(&without), "{name}");
    }
}
