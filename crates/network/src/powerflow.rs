//! Newton–Raphson power flow in polar coordinates (eqs. N4–N8) with a sparse Jacobian
//! factorised by faer's sparse LU.
//!
//! Unknowns are the angles of PV and PQ buses and the magnitudes of PQ buses; slack buses
//! (one or more per island) hold |V| and angle. The iteration stops when the largest
//! mismatch is below [`Options::tolerance_pu`], and fails with
//! [`NetworkError::NotConverged`] after [`Options::max_iterations`] — a solution is never
//! returned unconverged.

use std::collections::HashMap;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use num_complex::Complex64;

use crate::model::{BusKind, Network};
use crate::ybus::Ybus;
use crate::NetworkError;

/// What to do with an island (a set of buses joined by in-service branches) that has no
/// slack bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IslandPolicy {
    /// Fail with a message naming the island's buses.
    Refuse,
    /// Leave it out: its buses get |V| = 0 and are reported as not energised.
    DeEnergise,
}

/// Settings of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Largest active or reactive mismatch accepted, pu on the system base.
    pub tolerance_pu: f64,
    /// Newton iterations (Jacobian solves) allowed, counted over all Q-limit rounds.
    pub max_iterations: usize,
    /// Switch a PV bus whose generators' Q passes their summed limits to PQ at the limit
    /// and solve again (no switching back), as MATPOWER's `pf.enforce_q_lims = 1`.
    pub enforce_q_limits: bool,
    /// Start from |V| = 1 pu (set points at PV and slack buses) and the slack angles,
    /// instead of the file's voltages.
    pub flat_start: bool,
    pub islands: IslandPolicy,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            tolerance_pu: 1e-10,
            max_iterations: 30,
            enforce_q_limits: false,
            flat_start: false,
            islands: IslandPolicy::Refuse,
        }
    }
}

/// A converged power flow. Vectors follow the order of the network's buses, generators and
/// branches.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub vm_pu: Vec<f64>,
    pub va_rad: Vec<f64>,
    /// The kind each bus was solved as (a PV bus without a generator in service is PQ; a
    /// PV bus at its Q limit becomes PQ; buses not energised are `Isolated`).
    pub kind: Vec<BusKind>,
    pub energised: Vec<bool>,
    /// Newton iterations (Jacobian factorisations) over all rounds.
    pub iterations: usize,
    /// The largest mismatch at the solution, pu.
    pub mismatch_pu: f64,
    /// Buses switched from PV to PQ by the reactive limits, in the order they were switched.
    pub switched_to_pq: Vec<u32>,
    /// Generator outputs, pu (0 for generators out of service or at de-energised buses).
    pub gen_p_pu: Vec<f64>,
    pub gen_q_pu: Vec<f64>,
    /// Complex power entering each branch at its from and to ends, pu (eq. N8).
    pub flow_from_pu: Vec<Complex64>,
    pub flow_to_pu: Vec<Complex64>,
}

impl Solution {
    /// Bus voltage phasor `i`.
    pub fn voltage(&self, i: usize) -> Complex64 {
        Complex64::from_polar(self.vm_pu[i], self.va_rad[i])
    }
}

/// Per-bus data of the equations.
struct Buses {
    /// Σ constant-power load, pu.
    s_load: Vec<Complex64>,
    /// Σ constant-current load at 1 pu (eq. N5).
    s_curr: Vec<Complex64>,
    /// Σ in-service generation as scheduled (Q overridden at switched buses).
    s_gen: Vec<Complex64>,
}

/// Solve the power flow of `net` (eqs. N4–N7).
pub fn solve(net: &Network, opts: &Options) -> Result<Solution, NetworkError> {
    net.check()?;
    if !(opts.tolerance_pu > 0.0 && opts.tolerance_pu.is_finite()) {
        return Err(NetworkError::Topology(format!(
            "power flow tolerance {} pu must be > 0",
            opts.tolerance_pu
        )));
    }
    let n = net.buses.len();
    let bus_of = net.bus_index();
    let mut kind: Vec<BusKind> = net.buses.iter().map(|b| b.kind).collect();
    let mut energised: Vec<bool> = kind.iter().map(|k| *k != BusKind::Isolated).collect();

    // Generators in service at energised buses; PV buses without one are PQ.
    let gen_bus: Vec<usize> = net.generators.iter().map(|g| bus_of[&g.id.bus]).collect();
    let mut has_gen = vec![false; n];
    let mut v_set: Vec<Option<f64>> = vec![None; n];
    for (g, &i) in net.generators.iter().zip(&gen_bus) {
        if g.in_service {
            has_gen[i] = true;
            v_set[i].get_or_insert(g.v_set_pu);
        }
    }
    for i in 0..n {
        if kind[i] == BusKind::Pv && !has_gen[i] {
            kind[i] = BusKind::Pq;
        }
    }

    islands(net, &bus_of, &mut kind, &mut energised, opts.islands)?;
    let y = Ybus::build(net, &bus_of, &energised);

    let mut b = Buses {
        s_load: vec![Complex64::default(); n],
        s_curr: vec![Complex64::default(); n],
        s_gen: vec![Complex64::default(); n],
    };
    for l in net.loads.iter().filter(|l| l.in_service) {
        let i = bus_of[&l.id.bus];
        b.s_load[i] += Complex64::new(l.p_pu, l.q_pu);
        b.s_curr[i] += Complex64::new(l.ip_pu, l.iq_pu);
    }
    for (g, &i) in net.generators.iter().zip(&gen_bus) {
        if g.in_service {
            b.s_gen[i] += Complex64::new(g.p_pu, g.q_pu);
        }
    }

    let mut vm: Vec<f64> = net.buses.iter().map(|b| b.vm_pu).collect();
    let mut va: Vec<f64> = net.buses.iter().map(|b| b.va_rad).collect();
    for i in 0..n {
        if opts.flat_start {
            vm[i] = 1.0;
            if kind[i] != BusKind::Slack {
                va[i] = 0.0;
            }
        }
        if matches!(kind[i], BusKind::Pv | BusKind::Slack) {
            if let Some(v) = v_set[i] {
                vm[i] = v;
            }
        }
        if !energised[i] {
            vm[i] = 0.0;
            va[i] = 0.0;
        } else if vm[i].is_nan() || vm[i] <= 0.0 {
            vm[i] = 1.0;
        }
    }

    // Q limits per bus: sums over the bus's generators in service.
    let mut q_max = vec![0.0; n];
    let mut q_min = vec![0.0; n];
    for (g, &i) in net.generators.iter().zip(&gen_bus) {
        if g.in_service {
            q_max[i] += g.q_max_pu;
            q_min[i] += g.q_min_pu;
        }
    }

    let mut iterations = 0;
    let mut switched = Vec::new();
    let mut at_limit: Vec<Option<f64>> = vec![None; n];
    let mismatch = loop {
        let m = newton(
            &y,
            &kind,
            &energised,
            &b,
            &mut vm,
            &mut va,
            opts,
            &mut iterations,
            net,
        )?;
        if !opts.enforce_q_limits {
            break m;
        }
        let v: Vec<Complex64> = (0..n)
            .map(|i| Complex64::from_polar(vm[i], va[i]))
            .collect();
        let s = injections(&y, &v);
        let mut any = false;
        for i in 0..n {
            if kind[i] != BusKind::Pv {
                continue;
            }
            let q_gen = s[i].im + b.s_load[i].im + b.s_curr[i].im * vm[i];
            let limit = if q_gen > q_max[i] + opts.tolerance_pu {
                q_max[i]
            } else if q_gen < q_min[i] - opts.tolerance_pu {
                q_min[i]
            } else {
                continue;
            };
            kind[i] = BusKind::Pq;
            b.s_gen[i].im = limit;
            at_limit[i] = Some(limit);
            switched.push(net.buses[i].number);
            any = true;
        }
        if !any {
            break m;
        }
    };

    // Results.
    let v: Vec<Complex64> = (0..n)
        .map(|i| Complex64::from_polar(vm[i], va[i]))
        .collect();
    let s = injections(&y, &v);
    let (gen_p_pu, gen_q_pu) = dispatch(net, &gen_bus, &kind, &energised, &b, &s, &vm, &at_limit);
    let mut flow_from_pu = vec![Complex64::default(); net.branches.len()];
    let mut flow_to_pu = vec![Complex64::default(); net.branches.len()];
    for (k, br) in net.branches.iter().enumerate() {
        let (f, t) = (bus_of[&br.id.from], bus_of[&br.id.to]);
        if br.in_service && energised[f] && energised[t] {
            let [yff, yft, ytf, ytt] = br.admittances();
            flow_from_pu[k] = v[f] * (yff * v[f] + yft * v[t]).conj();
            flow_to_pu[k] = v[t] * (ytf * v[f] + ytt * v[t]).conj();
        }
    }
    for i in 0..n {
        if !energised[i] {
            kind[i] = BusKind::Isolated;
        }
    }
    Ok(Solution {
        vm_pu: vm,
        va_rad: va,
        kind,
        energised,
        iterations,
        mismatch_pu: mismatch,
        switched_to_pq: switched,
        gen_p_pu,
        gen_q_pu,
        flow_from_pu,
        flow_to_pu,
    })
}

/// `S = V ∘ conj(Y V)` (eq. N4).
fn injections(y: &Ybus, v: &[Complex64]) -> Vec<Complex64> {
    y.mul(v).iter().zip(v).map(|(i, v)| v * i.conj()).collect()
}

/// Connected components of energised buses over in-service branches; each must hold a
/// slack bus (else refused or de-energised by `policy`).
fn islands(
    net: &Network,
    bus_of: &HashMap<u32, usize>,
    kind: &mut [BusKind],
    energised: &mut [bool],
    policy: IslandPolicy,
) -> Result<(), NetworkError> {
    let n = net.buses.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for br in net.branches.iter().filter(|b| b.in_service) {
        let (f, t) = (bus_of[&br.id.from], bus_of[&br.id.to]);
        if energised[f] && energised[t] {
            let (a, b) = (find(&mut parent, f), find(&mut parent, t));
            parent[a] = b;
        }
    }
    let mut has_slack: HashMap<usize, bool> = HashMap::new();
    for i in (0..n).filter(|&i| energised[i]) {
        let r = find(&mut parent, i);
        *has_slack.entry(r).or_default() |= kind[i] == BusKind::Slack;
    }
    let mut dead: Vec<Vec<u32>> = Vec::new();
    let mut dead_root: HashMap<usize, usize> = HashMap::new();
    for i in (0..n).filter(|&i| energised[i]) {
        let r = find(&mut parent, i);
        if !has_slack[&r] {
            let k = *dead_root.entry(r).or_insert_with(|| {
                dead.push(Vec::new());
                dead.len() - 1
            });
            dead[k].push(net.buses[i].number);
        }
    }
    if dead.is_empty() {
        return Ok(());
    }
    match policy {
        IslandPolicy::Refuse => {
            let first = &dead[0];
            let shown: Vec<String> = first.iter().take(10).map(u32::to_string).collect();
            Err(NetworkError::Topology(format!(
                "{} island{} without a slack bus (buses {}{}); give each island a slack bus \
                 (type 3), mark its buses isolated (type 4), or de-energise such islands",
                dead.len(),
                if dead.len() == 1 { "" } else { "s" },
                shown.join(", "),
                if first.len() > 10 {
                    format!(" and {} more", first.len() - 10)
                } else {
                    String::new()
                }
            )))
        }
        IslandPolicy::DeEnergise => {
            for i in 0..n {
                if energised[i] && !has_slack[&find(&mut parent, i)] {
                    energised[i] = false;
                    kind[i] = BusKind::Isolated;
                }
            }
            Ok(())
        }
    }
}

/// Newton–Raphson from (`vm`, `va`) to the tolerance (eqs. N6, N7); returns the final
/// largest mismatch.
#[allow(clippy::too_many_arguments)]
fn newton(
    y: &Ybus,
    kind: &[BusKind],
    energised: &[bool],
    b: &Buses,
    vm: &mut [f64],
    va: &mut [f64],
    opts: &Options,
    iterations: &mut usize,
    net: &Network,
) -> Result<f64, NetworkError> {
    let n = y.n;
    // Unknown numbering: angles of PV and PQ buses, then magnitudes of PQ buses.
    let mut th_col = vec![usize::MAX; n];
    let mut vm_col = vec![usize::MAX; n];
    let mut m = 0;
    for i in 0..n {
        if energised[i] && matches!(kind[i], BusKind::Pv | BusKind::Pq) {
            th_col[i] = m;
            m += 1;
        }
    }
    for i in 0..n {
        if energised[i] && kind[i] == BusKind::Pq {
            vm_col[i] = m;
            m += 1;
        }
    }
    let mut v: Vec<Complex64> = (0..n)
        .map(|i| Complex64::from_polar(vm[i], va[i]))
        .collect();
    // Mismatch F (eq. N6): rows numbered like the unknowns (P rows at θ columns, Q rows
    // at |V| columns).
    let mismatch = |v: &[Complex64], vm: &[f64], f: &mut Vec<f64>| -> (f64, usize) {
        let s = injections(y, v);
        f.clear();
        f.resize(m, 0.0);
        let mut worst = (0.0f64, 0usize);
        for i in 0..n {
            if th_col[i] == usize::MAX {
                continue;
            }
            let spec = b.s_gen[i] - b.s_load[i] - b.s_curr[i] * vm[i];
            let d = s[i] - spec;
            f[th_col[i]] = d.re;
            let mut w = d.re.abs();
            if vm_col[i] != usize::MAX {
                f[vm_col[i]] = d.im;
                w = w.max(d.im.abs());
            }
            if w.is_nan() || w > worst.0 {
                worst = (w, i);
            }
        }
        worst
    };
    let mut f = Vec::new();
    let mut symbolic: Option<SymbolicLu<usize>> = None;
    let mut trip: Vec<Triplet<usize, usize, f64>> = Vec::new();
    loop {
        let (worst, at) = mismatch(&v, vm, &mut f);
        if worst < opts.tolerance_pu {
            return Ok(worst);
        }
        if m == 0 {
            return Ok(0.0);
        }
        if *iterations >= opts.max_iterations || !worst.is_finite() {
            return Err(NetworkError::NotConverged {
                iterations: *iterations,
                mismatch_pu: worst,
                bus: net.buses[at].number,
                tolerance_pu: opts.tolerance_pu,
                hint: if worst.is_finite() {
                    "; the case may have no solution (too much load) or need a better start".into()
                } else {
                    "; the iteration diverged".into()
                },
            });
        }
        *iterations += 1;
        // Jacobian (eq. N7) on Y's pattern.
        let current = y.mul(&v);
        trip.clear();
        for i in 0..n {
            let (rp, rq) = (th_col[i], vm_col[i]);
            if rp == usize::MAX {
                continue;
            }
            for (k, yik) in y.row(i) {
                if th_col[k] == usize::MAX && vm_col[k] == usize::MAX {
                    continue;
                }
                let a = v[i] * (yik * v[k]).conj();
                let mut ds_dth = Complex64::new(0.0, -1.0) * a;
                let mut ds_dvm = a / vm[k];
                if k == i {
                    ds_dth += Complex64::new(0.0, 1.0) * v[i] * current[i].conj();
                    ds_dvm += current[i].conj() * v[i] / vm[i] + b.s_curr[i];
                }
                if th_col[k] != usize::MAX {
                    trip.push(Triplet::new(rp, th_col[k], ds_dth.re));
                    if rq != usize::MAX {
                        trip.push(Triplet::new(rq, th_col[k], ds_dth.im));
                    }
                }
                if vm_col[k] != usize::MAX {
                    trip.push(Triplet::new(rp, vm_col[k], ds_dvm.re));
                    if rq != usize::MAX {
                        trip.push(Triplet::new(rq, vm_col[k], ds_dvm.im));
                    }
                }
            }
        }
        let singular = |what: String| NetworkError::NotConverged {
            iterations: *iterations,
            mismatch_pu: worst,
            bus: net.buses[at].number,
            tolerance_pu: opts.tolerance_pu,
            hint: format!("; the Jacobian is singular ({what})"),
        };
        let jac = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &trip)
            .map_err(|e| singular(format!("{e:?}")))?;
        if symbolic.is_none() {
            symbolic =
                Some(SymbolicLu::try_new(jac.symbolic()).map_err(|e| singular(format!("{e:?}")))?);
        }
        let sym = symbolic.clone().expect("set above");
        let lu =
            Lu::try_new_with_symbolic(sym, jac.as_ref()).map_err(|e| singular(format!("{e:?}")))?;
        let mut dx = faer::Mat::<f64>::from_fn(m, 1, |r, _| -f[r]);
        lu.solve_in_place(dx.as_mut());
        if (0..m).any(|r| !dx[(r, 0)].is_finite()) {
            return Err(singular("the update is not finite".into()));
        }
        for i in 0..n {
            if th_col[i] != usize::MAX {
                va[i] += dx[(th_col[i], 0)];
            }
            if vm_col[i] != usize::MAX {
                vm[i] += dx[(vm_col[i], 0)];
            }
            if energised[i] {
                v[i] = Complex64::from_polar(vm[i], va[i]);
            }
        }
    }
}

/// Generator outputs from the bus injections: at PQ buses as scheduled; at PV buses P as
/// scheduled and the bus's Q shared; at slack buses the first generator takes the P not
/// scheduled on the others, and Q is shared. Q is shared in proportion to the generators'
/// Q ranges when all are finite and their sum is positive, else equally (MATPOWER's rule).
#[allow(clippy::too_many_arguments)]
fn dispatch(
    net: &Network,
    gen_bus: &[usize],
    kind: &[BusKind],
    energised: &[bool],
    b: &Buses,
    s: &[Complex64],
    vm: &[f64],
    at_limit: &[Option<f64>],
) -> (Vec<f64>, Vec<f64>) {
    let ng = net.generators.len();
    let mut p = vec![0.0; ng];
    let mut q = vec![0.0; ng];
    let mut at_bus: HashMap<usize, Vec<usize>> = HashMap::new();
    for (k, g) in net.generators.iter().enumerate() {
        if g.in_service && energised[gen_bus[k]] {
            at_bus.entry(gen_bus[k]).or_default().push(k);
            p[k] = g.p_pu;
            q[k] = g.q_pu;
        }
    }
    for (&i, gens) in &at_bus {
        let total = s[i] + b.s_load[i] + b.s_curr[i] * vm[i];
        if kind[i] == BusKind::Slack {
            let others: f64 = gens[1..].iter().map(|&k| p[k]).sum();
            p[gens[0]] = total.re - others;
        }
        if let Some(limit) = at_limit[i] {
            // At a limit every generator of the bus sits at its own limit.
            let upper: f64 = gens.iter().map(|&k| net.generators[k].q_max_pu).sum();
            for &k in gens {
                let g = &net.generators[k];
                q[k] = if limit == upper {
                    g.q_max_pu
                } else {
                    g.q_min_pu
                };
            }
            continue;
        }
        if matches!(kind[i], BusKind::Slack | BusKind::Pv) {
            let ranges: Vec<f64> = gens
                .iter()
                .map(|&k| net.generators[k].q_max_pu - net.generators[k].q_min_pu)
                .collect();
            let sum: f64 = ranges.iter().sum();
            if ranges.iter().all(|r| r.is_finite()) && sum > 0.0 {
                let qmin: f64 = gens.iter().map(|&k| net.generators[k].q_min_pu).sum();
                for (j, &k) in gens.iter().enumerate() {
                    q[k] = net.generators[k].q_min_pu + (total.im - qmin) * ranges[j] / sum;
                }
            } else {
                for &k in gens {
                    q[k] = total.im / gens.len() as f64;
                }
            }
        }
    }
    (p, q)
}
