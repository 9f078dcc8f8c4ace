//! One point of a network sweep (docs/sweeps.md "Network sweeps"): a network scenario run
//! with its relays, reduced to one row — stability, the IBR share, and how many relays fell
//! in each verdict class (docs/network-relays.md §5), with the mis-operating relays named.
//!
//! The row's `verdict` summarises the network: `correct` when every relay is, else the
//! class most relays fell in (ties: the order of [`NetVerdict::ALL`], which puts missed
//! faults before trips on swings before OST mistakes), so a map coloured by it shows where
//! and how relays mis-operate.

use gfmswing_netrelay::NetVerdict;

use crate::network::{ibr_share, run_network_with, NetworkScenario};
use crate::table::{Column, Table};

/// What one network point gave (the parts that go into its row).
#[derive(Debug, Clone, PartialEq)]
pub struct NetPoint {
    /// GFMs in the run and their share of the generation ([`ibr_share`]).
    pub gfms: usize,
    pub ibr_share: f64,
    /// No machine or GFM lost synchronism.
    pub stable: bool,
    /// Devices that lost synchronism, and the first loss.
    pub lost_devices: usize,
    pub first_loss_s: Option<f64>,
    /// Largest angle of any device from the reference, degrees.
    pub max_angle_deg: f64,
    pub relays: usize,
    /// Relays per verdict class, in the order of [`NetVerdict::ALL`].
    pub by_verdict: [usize; 7],
    /// Ids of the relays whose verdict is not `correct`, in placement order.
    pub misoperating: Vec<String>,
    /// Relays that asserted PSB, tripped OST, tripped a zone.
    pub psb_relays: usize,
    pub ost_relays: usize,
    pub zone_trip_relays: usize,
    /// Breakers opened by relays, and the first relay trip.
    pub breakers_opened: usize,
    pub first_trip_s: Option<f64>,
    /// The lines holding the electrical centre (`FROM-TO#CKT`).
    pub electrical_centre: Vec<String>,
}

impl NetPoint {
    /// The row's `verdict` (module docs).
    pub fn verdict(&self) -> NetVerdict {
        let mut best: Option<(usize, NetVerdict)> = None;
        for (k, v) in NetVerdict::ALL.iter().enumerate().skip(1) {
            let n = self.by_verdict[k];
            if n > 0 && best.is_none_or(|(m, _)| n > m) {
                best = Some((n, *v));
            }
        }
        best.map_or(NetVerdict::Correct, |(_, v)| v)
    }

    pub fn misoperations(&self) -> usize {
        self.relays - self.by_verdict[0]
    }
}

/// Run one network point.
pub fn evaluate(sc: &NetworkScenario) -> Result<NetPoint, String> {
    let r = run_network_with(sc, false).map_err(|e| e.to_string())?;
    let st = &r.run.stability;
    let mut by_verdict = [0usize; 7];
    let mut misoperating = Vec::new();
    for x in &r.relays {
        let k = NetVerdict::ALL
            .iter()
            .position(|v| *v == x.verdict)
            .unwrap_or(0);
        by_verdict[k] += 1;
        if x.verdict != NetVerdict::Correct {
            misoperating.push(x.report.id.clone());
        }
    }
    let o = |f: &dyn Fn(&gfmswing_relay::RelayOutcome) -> bool| {
        r.relays.iter().filter(|x| f(&x.report.outcome)).count()
    };
    Ok(NetPoint {
        gfms: sc.devices.gfm.len(),
        ibr_share: ibr_share(&sc.network, &r.powerflow, &sc.devices),
        stable: st.lost_at_s.iter().all(Option::is_none),
        lost_devices: st.lost_at_s.iter().flatten().count(),
        first_loss_s: st.lost_at_s.iter().flatten().copied().reduce(f64::min),
        max_angle_deg: st
            .max_angle_deg
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        relays: r.relays.len(),
        by_verdict,
        misoperating,
        psb_relays: o(&|x| x.psb),
        ost_relays: o(&|x| x.ost),
        zone_trip_relays: o(&|x| !x.zone_trips.is_empty()),
        breakers_opened: r
            .relays
            .iter()
            .filter(|x| x.report.breaker_open_s.is_some())
            .count(),
        first_trip_s: r
            .relays
            .iter()
            .filter_map(|x| x.report.outcome.first_trip_s)
            .reduce(f64::min),
        electrical_centre: r
            .electrical_centre
            .iter()
            .map(|b| format!("{}-{}#{}", b.from, b.to, b.ckt))
            .collect(),
    })
}

/// The outcome columns of a network sweep, one entry of `ok` per row (`None`: the point
/// failed; its cells are empty).
pub fn push_columns(t: &mut Table, ok: &[Option<&NetPoint>]) {
    let f = |g: &dyn Fn(&NetPoint) -> f64| {
        Column::F64(ok.iter().map(|o| o.map_or(f64::NAN, g)).collect())
    };
    let b = |g: &dyn Fn(&NetPoint) -> bool| Column::Bool(ok.iter().map(|o| o.map(g)).collect());
    let s = |g: &dyn Fn(&NetPoint) -> String| {
        Column::Text(ok.iter().map(|o| o.map(g).unwrap_or_default()).collect())
    };
    let i = |g: &dyn Fn(&NetPoint) -> usize| {
        Column::I64(ok.iter().map(|o| o.map(|p| g(p) as i64)).collect())
    };
    t.push("gfms", i(&|p| p.gfms));
    t.push("ibr_share", f(&|p| p.ibr_share));
    t.push("stable", b(&|p| p.stable));
    t.push("lost_devices", i(&|p| p.lost_devices));
    t.push("first_loss_s", f(&|p| p.first_loss_s.unwrap_or(f64::NAN)));
    t.push("max_angle_deg", f(&|p| p.max_angle_deg));
    t.push("relays", i(&|p| p.relays));
    for (k, v) in NetVerdict::ALL.iter().enumerate() {
        t.push(&format!("relays.{}", v.as_str()), i(&|p| p.by_verdict[k]));
    }
    t.push("misoperations", i(&NetPoint::misoperations));
    t.push("misoperating", s(&|p| p.misoperating.join(";")));
    t.push("psb_relays", i(&|p| p.psb_relays));
    t.push("ost_relays", i(&|p| p.ost_relays));
    t.push("zone_trip_relays", i(&|p| p.zone_trip_relays));
    t.push("breakers_opened", i(&|p| p.breakers_opened));
    t.push("first_trip_s", f(&|p| p.first_trip_s.unwrap_or(f64::NAN)));
    t.push("electrical_centre", s(&|p| p.electrical_centre.join(";")));
    t.push("verdict", s(&|p| p.verdict().as_str().to_string()));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(by_verdict: [usize; 7]) -> NetPoint {
        NetPoint {
            gfms: 0,
            ibr_share: 0.0,
            stable: true,
            lost_devices: 0,
            first_loss_s: None,
            max_angle_deg: 0.0,
            relays: by_verdict.iter().sum(),
            by_verdict,
            misoperating: vec![],
            psb_relays: 0,
            ost_relays: 0,
            zone_trip_relays: 0,
            breakers_opened: 0,
            first_trip_s: None,
            electrical_centre: vec![],
        }
    }

    /// The row verdict: correct only when every relay is; else the most frequent
    /// mis-operation, ties to the earlier class of `NetVerdict::ALL`.
    #[test]
    fn the_row_verdict_is_the_most_frequent_misoperation() {
        assert_eq!(point([5, 0, 0, 0, 0, 0, 0]).verdict(), NetVerdict::Correct);
        assert_eq!(
            point([60, 0, 0, 1, 0, 0, 0]).verdict(),
            NetVerdict::TripOnStableSwing
        );
        assert_eq!(
            point([1, 0, 0, 1, 0, 0, 3]).verdict(),
            NetVerdict::OstAwayFromCentre
        );
        assert_eq!(
            point([1, 2, 0, 0, 0, 2, 0]).verdict(),
            NetVerdict::MissedFault
        );
        assert_eq!(point([3, 0, 0, 2, 0, 0, 1]).misoperations(), 3);
    }
}
