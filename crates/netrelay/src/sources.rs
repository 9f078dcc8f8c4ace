//! The two-source equivalent seen by a relay (docs/network-relays.md §2, rule 9): the
//! Thevenin (source) impedances behind the two ends of its line, for setting ΔT_PSB from
//! the fastest swing (`rules::psb_timer`).
//!
//! 1. **The network with its sources.** The bus admittance matrix of the power flow's
//!    energised network (eq. N3), plus every load as the admittance that draws its
//!    power-flow power at its power-flow voltage (`y = (P − jQ)/|V|²`, constant-current
//!    parts at `|V|`), plus every in-service generator as its source impedance to ground
//!    (`ZSORCE` of a RAW file, else `j·x_gen` with `Rules::source_x_pu` on its `MBASE`),
//!    converted to the system base. Buses not energised are identity rows.
//! 2. **The two-port.** With `Z = Y⁻¹` (one sparse LU, two solves per relay) the network
//!    reduced to the line's ends k (the relay's bus) and m is `Y2 = [[Zkk, Zkm], [Zmk, Zmm]]⁻¹`.
//! 3. **Without the line.** `Y' = Y2 − Y_line` (the line's own 2×2, eq. N2, oriented from
//!    the relay's end). The π of `Y'` has shunts `Y'kk + Y'km` at k and `Y'mm + Y'mk` at m:
//!    the source impedances `Z_S = 1/(Y'kk + Y'km)`, `Z_R = 1/(Y'mm + Y'mk)`. Its series
//!    element (the parallel path through the rest of the network) is left out: the classic
//!    two-source equivalent, `Z_total = Z_S + Z_L + Z_R`.

use std::collections::HashMap;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;
use gfmswing_network::ybus::Ybus;
use gfmswing_network::{BranchEnd, Network, Solution};
use num_complex::Complex64 as C;

use crate::placement::RelayAt;

/// The factorised network with its sources (module docs, step 1).
pub struct Sources {
    lu: Lu<usize, C>,
    n: usize,
    bus_of: HashMap<u32, usize>,
}

impl Sources {
    /// Step 1 for `net` at its power flow `pf`, generators without a source impedance at
    /// `x_gen_pu` on their own base.
    pub fn new(net: &Network, pf: &Solution, x_gen_pu: f64) -> Result<Sources, String> {
        let bus_of = net.bus_index();
        let n = net.buses.len();
        if pf.energised.len() != n || pf.vm_pu.len() != n {
            return Err("the power flow does not belong to the network".into());
        }
        let y = Ybus::build(net, &bus_of, &pf.energised);
        let mut diag = vec![C::default(); n];
        for l in net.loads.iter().filter(|l| l.in_service) {
            let i = bus_of[&l.id.bus];
            let v = pf.vm_pu[i];
            if v > 0.0 {
                diag[i] += C::new(l.p_pu, -l.q_pu) / (v * v) + C::new(l.ip_pu, -l.iq_pu) / v;
            }
        }
        for g in net.generators.iter().filter(|g| g.in_service) {
            let i = bus_of[&g.id.bus];
            let z =
                g.zsource_mbase.unwrap_or(C::new(0.0, x_gen_pu)) * (net.sbase_mva / g.mbase_mva);
            let yg = C::new(1.0, 0.0) / z;
            if yg.re.is_finite() && yg.im.is_finite() {
                diag[i] += yg;
            }
        }
        let mut entries = Vec::with_capacity(y.val.len() + n);
        for (i, &d) in diag.iter().enumerate() {
            if !pf.energised[i] {
                entries.push(Triplet::new(i, i, C::new(1.0, 0.0)));
                continue;
            }
            // Every row holds its diagonal entry (`Ybus`), which takes the sources.
            for (k, v) in y.row(i) {
                if pf.energised[k] {
                    let v = if k == i { v + d } else { v };
                    entries.push(Triplet::new(i, k, v));
                }
            }
        }
        let fail = |e: String| format!("the network with its sources cannot be factorised ({e})");
        let mat = SparseColMat::<usize, C>::try_new_from_triplets(n, n, &entries)
            .map_err(|e| fail(format!("{e:?}")))?;
        let sym = SymbolicLu::try_new(mat.symbolic()).map_err(|e| fail(format!("{e:?}")))?;
        let lu =
            Lu::try_new_with_symbolic(sym, mat.as_ref()).map_err(|e| fail(format!("{e:?}")))?;
        Ok(Sources { lu, n, bus_of })
    }

    /// `(Z_S, Z_R)` behind the relay's bus and the remote bus (steps 2–3); `None` when the
    /// line is not in the network, an end is not energised, or an end has no source (an
    /// infinite or non-finite impedance).
    pub fn pair(&self, net: &Network, at: &RelayAt) -> Option<(C, C)> {
        let b = net.branch(&at.branch).filter(|b| b.in_service)?;
        let (k, m) = (
            *self.bus_of.get(&at.bus())?,
            *self.bus_of.get(&at.remote())?,
        );
        if k == m {
            return None;
        }
        let mut cols = Mat::<C>::zeros(self.n, 2);
        cols[(k, 0)] = C::new(1.0, 0.0);
        cols[(m, 1)] = C::new(1.0, 0.0);
        self.lu.solve_in_place(cols.as_mut());
        let z = [[cols[(k, 0)], cols[(k, 1)]], [cols[(m, 0)], cols[(m, 1)]]];
        let det = z[0][0] * z[1][1] - z[0][1] * z[1][0];
        let y2 = [
            [z[1][1] / det, -z[0][1] / det],
            [-z[1][0] / det, z[0][0] / det],
        ];
        let [ff, ft, tf, tt] = b.admittances();
        let line = match at.end {
            BranchEnd::From => [[ff, ft], [tf, tt]],
            BranchEnd::To => [[tt, tf], [ft, ff]],
        };
        let yk = y2[0][0] - line[0][0] + y2[0][1] - line[0][1];
        let ym = y2[1][1] - line[1][1] + y2[1][0] - line[1][0];
        let (zs, zr) = (C::new(1.0, 0.0) / yk, C::new(1.0, 0.0) / ym);
        let ok = |x: C| x.re.is_finite() && x.im.is_finite() && x.norm() < 1e6;
        (ok(zs) && ok(zr)).then_some((zs, zr))
    }
}
