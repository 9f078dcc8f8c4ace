//! The relay columns of a run's trace and a replay's measurements (`relay_r_pu`,
//! `relay_x_pu`, `relay_region`, `relay_psb`, `relay_pickup`, `relay_trips`;
//! docs/outputs.md), written the same way for both.

use gfmswing_relay::state::{join_names, states_at};
use gfmswing_relay::{Element, ZoneId};
use gfmswing_study::table::{Column, Table};

/// Append the relay columns (`relay_r_pu`, `relay_x_pu`, `relay_region`, `relay_psb`,
/// `relay_pickup`, `relay_trips`) for the instants `t` (`pre`: the row before a switching),
/// the measured impedances `z` and the relay's event log. Shared by the run trace and the
/// replay's `measurements` table.
pub fn push_relay_columns(
    t: &mut Table,
    times: &[f64],
    pre: &[bool],
    z: &[Option<num_complex::Complex64>],
    events: &[gfmswing_relay::RelayEvent],
) {
    t.push(
        "relay_r_pu",
        Column::F64(z.iter().map(|z| z.map_or(f64::NAN, |z| z.re)).collect()),
    );
    t.push(
        "relay_x_pu",
        Column::F64(z.iter().map(|z| z.map_or(f64::NAN, |z| z.im)).collect()),
    );
    let states = states_at(events, times, pre);
    t.push(
        "relay_region",
        Column::Text(states.iter().map(|s| s.region_name().to_string()).collect()),
    );
    t.push(
        "relay_psb",
        Column::Bool(states.iter().map(|s| Some(s.psb)).collect()),
    );
    t.push(
        "relay_pickup",
        Column::Text(
            states
                .iter()
                .map(|s| join_names(&s.picked_up, ZoneId::name))
                .collect(),
        ),
    );
    t.push(
        "relay_trips",
        Column::Text(
            states
                .iter()
                .map(|s| join_names(&s.tripped, Element::name))
                .collect(),
        ),
    );
}
