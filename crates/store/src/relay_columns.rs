//! The relay columns of a run's trace and a replay's measurements (`relay_r_pu`,
//! `relay_x_pu`, `relay_region`, `relay_psb`, `relay_pickup`, `relay_trips`;
//! docs/outputs.md), written the same way for both.

use std::collections::HashMap;

use gfmswing_relay::state::{join_names, states_at};
use gfmswing_relay::{Element, ZoneId};
use gfmswing_study::table::{Column, Table};

/// A text column built dictionary-encoded: each row a code into `cats` (`-1`: empty), the
/// distinct texts made once. A trace's texts (regions, sides, picked-up zones) come in long
/// runs, so a row costs a comparison with the previous row's key, no allocation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DictText {
    pub codes: Vec<i32>,
    pub cats: Vec<String>,
    /// The code of each text of `cats`.
    index: HashMap<String, i32>,
}

impl DictText {
    /// The code of `text` (a new text joins `cats`; `""` is `-1`).
    fn code_of(&mut self, text: &str) -> i32 {
        if text.is_empty() {
            return -1;
        }
        if let Some(&k) = self.index.get(text) {
            return k;
        }
        let k = self.cats.len() as i32;
        self.cats.push(text.to_string());
        self.index.insert(text.to_string(), k);
        k
    }

    /// One row per item of `keys`, its text `text(key)`, computed only where the key
    /// differs from the previous row's.
    pub fn from_keys<K: PartialEq>(keys: &[K], text: impl Fn(&K) -> String) -> DictText {
        let mut d = DictText::default();
        d.codes.reserve(keys.len());
        let mut last: Option<(&K, i32)> = None;
        for k in keys {
            let code = match last {
                Some((prev, c)) if prev == k => c,
                _ => d.code_of(&text(k)),
            };
            last = Some((k, code));
            d.codes.push(code);
        }
        d
    }

    /// The column with one `String` per row (empty for `-1`).
    pub fn into_column(self) -> Column {
        Column::Text(
            self.codes
                .iter()
                .map(|&c| usize::try_from(c).map_or(String::new(), |k| self.cats[k].clone()))
                .collect(),
        )
    }
}

/// A column of a run's trace or a replay's measurements: plain, or text dictionary-encoded.
#[derive(Debug, Clone, PartialEq)]
pub enum TraceColumn {
    Plain(Column),
    Dict(DictText),
}

impl TraceColumn {
    pub fn into_column(self) -> Column {
        match self {
            TraceColumn::Plain(c) => c,
            TraceColumn::Dict(d) => d.into_column(),
        }
    }
}

/// Named trace columns as a [`Table`].
pub fn table_of(columns: Vec<(String, TraceColumn)>) -> Table {
    let mut t = Table::default();
    for (name, c) in columns {
        t.push(&name, c.into_column());
    }
    t
}

/// The relay columns (`relay_r_pu`, `relay_x_pu`, `relay_region`, `relay_psb`,
/// `relay_pickup`, `relay_trips`) for the instants `t` (`pre`: the row before a switching),
/// the measured impedances `z` and the relay's event log, text columns dictionary-encoded.
pub fn relay_columns(
    times: &[f64],
    pre: &[bool],
    z: &[Option<num_complex::Complex64>],
    events: &[gfmswing_relay::RelayEvent],
) -> Vec<(String, TraceColumn)> {
    let states = states_at(events, times, pre);
    let plain = |c: Column| TraceColumn::Plain(c);
    vec![
        (
            "relay_r_pu".into(),
            plain(Column::F64(
                z.iter().map(|z| z.map_or(f64::NAN, |z| z.re)).collect(),
            )),
        ),
        (
            "relay_x_pu".into(),
            plain(Column::F64(
                z.iter().map(|z| z.map_or(f64::NAN, |z| z.im)).collect(),
            )),
        ),
        (
            "relay_region".into(),
            TraceColumn::Dict(DictText::from_keys(&states, |s| {
                s.region_name().to_string()
            })),
        ),
        (
            "relay_psb".into(),
            plain(Column::Bool(states.iter().map(|s| Some(s.psb)).collect())),
        ),
        (
            "relay_pickup".into(),
            TraceColumn::Dict(DictText::from_keys(
                &states.iter().map(|s| &s.picked_up).collect::<Vec<_>>(),
                |p| join_names(p, ZoneId::name),
            )),
        ),
        (
            "relay_trips".into(),
            TraceColumn::Dict(DictText::from_keys(
                &states.iter().map(|s| &s.tripped).collect::<Vec<_>>(),
                |p| join_names(p, Element::name),
            )),
        ),
    ]
}

/// Append the relay columns ([`relay_columns`]) to `t`. Shared by the run trace and the
/// replay's `measurements` table.
pub fn push_relay_columns(
    t: &mut Table,
    times: &[f64],
    pre: &[bool],
    z: &[Option<num_complex::Complex64>],
    events: &[gfmswing_relay::RelayEvent],
) {
    for (name, c) in relay_columns(times, pre, z, events) {
        t.push(&name, c.into_column());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Codes index the distinct texts in order of first appearance, empty texts are −1, a
    /// text is computed only where the key changes, and expanding gives the texts back.
    #[test]
    fn dictionary_text_codes_first_appearances_and_expands_back() {
        let keys = [0, 0, 1, 1, 2, 0, 2, 3];
        let names = ["", "OUT", "MID", "INN"];
        let calls = std::cell::Cell::new(0);
        let d = DictText::from_keys(&keys, |k| {
            calls.set(calls.get() + 1);
            names[*k].to_string()
        });
        assert_eq!(d.codes, [-1, -1, 0, 0, 1, -1, 1, 2]);
        assert_eq!(d.cats, ["OUT", "MID", "INN"]);
        assert_eq!(calls.get(), 6, "one text per change of key");
        let Column::Text(v) = d.into_column() else {
            panic!("a text column")
        };
        assert_eq!(v, keys.iter().map(|k| names[*k]).collect::<Vec<_>>());
    }
}
