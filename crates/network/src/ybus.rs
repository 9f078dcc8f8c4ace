//! The bus admittance matrix (eq. N3), in compressed rows.

use num_complex::Complex64;

use crate::model::Network;

/// `Y` in compressed sparse rows over the network's bus indices; every row holds its
/// diagonal entry (possibly zero) so that the Jacobian's pattern never depends on values.
#[derive(Debug, Clone)]
pub struct Ybus {
    pub n: usize,
    pub row_start: Vec<usize>,
    pub col: Vec<usize>,
    pub val: Vec<Complex64>,
}

impl Ybus {
    /// Entries `(column, value)` of row `i`.
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, Complex64)> + '_ {
        let r = self.row_start[i]..self.row_start[i + 1];
        self.col[r.clone()]
            .iter()
            .copied()
            .zip(self.val[r].iter().copied())
    }

    /// `Y` of `net` (eq. N3): the in-service branches whose both ends are `energised`, the
    /// in-service shunts, and the constant-admittance parts of loads (eq. N5), at energised
    /// buses. `bus_of` maps bus numbers to indices.
    pub fn build(
        net: &Network,
        bus_of: &std::collections::HashMap<u32, usize>,
        energised: &[bool],
    ) -> Ybus {
        let n = net.buses.len();
        let mut t: Vec<(usize, usize, Complex64)> =
            (0..n).map(|i| (i, i, Complex64::default())).collect();
        for br in net.branches.iter().filter(|b| b.in_service) {
            let (f, to) = (bus_of[&br.id.from], bus_of[&br.id.to]);
            if !(energised[f] && energised[to]) {
                continue;
            }
            let [yff, yft, ytf, ytt] = br.admittances();
            t.extend([(f, f, yff), (f, to, yft), (to, f, ytf), (to, to, ytt)]);
        }
        for s in net.shunts.iter().filter(|s| s.in_service) {
            let i = bus_of[&s.id.bus];
            t.push((i, i, Complex64::new(s.g_pu, s.b_pu)));
        }
        for l in net.loads.iter().filter(|l| l.in_service) {
            let i = bus_of[&l.id.bus];
            t.push((i, i, Complex64::new(l.yp_pu, -l.yq_pu)));
        }
        t.sort_by_key(|&(i, k, _)| (i, k));
        let mut row_start = vec![0; n + 1];
        let mut col = Vec::with_capacity(t.len());
        let mut val: Vec<Complex64> = Vec::with_capacity(t.len());
        let mut last: Option<(usize, usize)> = None;
        for (i, k, y) in t {
            if last == Some((i, k)) {
                *val.last_mut().expect("an entry before") += y;
            } else {
                col.push(k);
                val.push(y);
                row_start[i + 1] += 1;
                last = Some((i, k));
            }
        }
        for i in 0..n {
            row_start[i + 1] += row_start[i];
        }
        Ybus {
            n,
            row_start,
            col,
            val,
        }
    }

    /// `Y·V`.
    pub fn mul(&self, v: &[Complex64]) -> Vec<Complex64> {
        (0..self.n)
            .map(|i| self.row(i).map(|(k, y)| y * v[k]).sum())
            .collect()
    }
}
