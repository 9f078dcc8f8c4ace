//! The network's algebraic equations for one topology (docs/network.md N19–N21): the
//! admittance matrix of buses, fault nodes and open branch ends with the loads as constant
//! admittances and the machines' Norton admittances, factorised once (faer's sparse LU),
//! and reduced to the ports where devices connect: `V_P = v0 + Z_PP · I_P` (N20).

use std::collections::HashMap;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;
use gfmswing_network::{Branch, BranchKind, Network};
use num_complex::Complex64;

use crate::NetSimError;

type C = Complex64;

/// Where a fault is: a bus (index), or a point `m` ∈ (0, 1) of a line from its from end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Site {
    Bus(usize),
    Branch { index: usize, m: f64 },
}

/// A fault in force: three-phase to ground through `z` (0: bolted, the node held at 0 V).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveFault {
    pub site: Site,
    pub z: C,
}

/// What changes between segments: branch ends, faults, loads, devices in service.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// Per branch: `[from end closed, to end closed]` (an out-of-service branch: both open).
    pub closed: Vec<[bool; 2]>,
    pub faults: Vec<ActiveFault>,
    /// Per load: its admittance (N19), pu on the system base.
    pub load_y: Vec<C>,
}

/// A device's connection: its port bus, its Norton admittance to ground (system base) and,
/// for a held-voltage infinite bus, the voltage it holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tap {
    pub bus: usize,
    pub y: C,
    pub held: Option<C>,
}

/// The static data: buses, branches and shunts of the network, indexed.
#[derive(Debug, Clone)]
pub struct Static {
    pub bus_number: Vec<u32>,
    pub bus_of: HashMap<u32, usize>,
    /// `(from index, to index, branch)`.
    pub branches: Vec<(usize, usize, Branch)>,
    /// Σ in-service fixed shunts per bus.
    pub shunt_y: Vec<C>,
    /// The bus index of each load.
    pub load_bus: Vec<usize>,
}

impl Static {
    pub fn new(net: &Network) -> Static {
        let bus_of = net.bus_index();
        let mut shunt_y = vec![C::default(); net.buses.len()];
        for s in net.shunts.iter().filter(|s| s.in_service) {
            shunt_y[bus_of[&s.id.bus]] += C::new(s.g_pu, s.b_pu);
        }
        Static {
            bus_number: net.buses.iter().map(|b| b.number).collect(),
            branches: net
                .branches
                .iter()
                .map(|b| (bus_of[&b.id.from], bus_of[&b.id.to], b.clone()))
                .collect(),
            load_bus: net.loads.iter().map(|l| bus_of[&l.id.bus]).collect(),
            shunt_y,
            bus_of,
        }
    }
    pub fn n_bus(&self) -> usize {
        self.bus_number.len()
    }
}

/// The network of one topology, reduced to its ports.
pub struct Reduced {
    /// Which reduction this is: distinct for every one built in the process (an observer
    /// tells from it that the topology may have changed).
    pub id: u64,
    /// Node count: buses, then fault points on branches, then open branch ends.
    pub nodes: usize,
    lu: Lu<usize, C>,
    /// Port node of each tap.
    pub port_of_tap: Vec<usize>,
    /// The distinct port nodes.
    pub ports: Vec<usize>,
    /// Whether each port's voltage is held (an infinite bus, a bolted fault).
    pub port_held: Vec<bool>,
    /// Columns of `Z_PP` (N20), row-major `ports × nc`: every port's when the reduction is
    /// dense, else only the column ports' (GFMs); rows and columns of held nodes are 0.
    z: Vec<C>,
    nc: usize,
    /// The column of each port in `z` (`usize::MAX`: none).
    col_of_port: Vec<usize>,
    /// Node voltages due to the held voltages alone (N20's `v0` on every node).
    v_held: Vec<C>,
    /// `v0` at the ports.
    pub v0: Vec<C>,
    /// The admittance rows of the held nodes (their current into the network, N20).
    held_rows: HashMap<usize, Vec<(usize, C)>>,
    /// `Z_NP` (every node × ports, column-major; real parts, then imaginary parts) when it
    /// is small enough to keep: node voltages are then a product instead of a solve.
    z_np: Option<[Vec<f64>; 2]>,
    /// Per branch, `[from end, to end]`: how the current into the branch at a closed end
    /// follows from the node voltages (`None`: the end is open).
    pub ends: Vec<[Option<EndCurrent>; 2]>,
}

/// The current into a branch at one closed end (N25): `y_self·V[node] + y_other·V[other]`,
/// from the π section that end belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndCurrent {
    pub node: usize,
    pub other: usize,
    pub y_self: C,
    pub y_other: C,
}

impl EndCurrent {
    #[inline]
    pub fn current(&self, v: &[C]) -> C {
        self.y_self * v[self.node] + self.y_other * v[self.other]
    }
}

/// Up to this many ports the reduction is dense (N20).
const DENSE_PORTS: usize = 64;

/// Largest `nodes × ports` for which `Z_NP` is kept (3.2 MB).
const Z_NP_MAX: usize = 200_000;

/// A section of a branch between two nodes, as a π branch (N2).
fn stamp_section(trip: &mut Vec<(usize, usize, C)>, a: usize, b: usize, y: [C; 4]) {
    trip.extend([(a, a, y[0]), (a, b, y[1]), (b, a, y[2]), (b, b, y[3])]);
}

impl Reduced {
    /// Build and factorise the network for `topo` with the devices' `taps` (N19–N21).
    /// `column_taps`: taps whose port must have a column of `Z_PP` (the GFMs').
    pub fn build(
        st: &Static,
        topo: &Topology,
        taps: &[Tap],
        column_taps: &[usize],
    ) -> Result<Reduced, NetSimError> {
        let n_bus = st.n_bus();
        let mut nodes = n_bus;
        let mut trip: Vec<(usize, usize, C)> = Vec::new();
        let mut held: HashMap<usize, C> = HashMap::new();
        for (i, y) in st.shunt_y.iter().enumerate() {
            trip.push((i, i, *y));
        }
        for (&b, y) in st.load_bus.iter().zip(&topo.load_y) {
            trip.push((b, b, *y));
        }
        // Branches: a fault point splits a line in two sections (N21); an open end is a
        // node of its own, joined to nothing else.
        let mut ends: Vec<[Option<EndCurrent>; 2]> = vec![[None, None]; st.branches.len()];
        let end_pair = |a: usize, b: usize, y: [C; 4], cf: bool, ct: bool| {
            [
                cf.then_some(EndCurrent {
                    node: a,
                    other: b,
                    y_self: y[0],
                    y_other: y[1],
                }),
                ct.then_some(EndCurrent {
                    node: b,
                    other: a,
                    y_self: y[3],
                    y_other: y[2],
                }),
            ]
        };
        for (k, (f, t, br)) in st.branches.iter().enumerate() {
            let [cf, ct] = topo.closed[k];
            if !cf && !ct {
                continue;
            }
            let mut end = |closed: bool, bus: usize| {
                if closed {
                    bus
                } else {
                    nodes += 1;
                    nodes - 1
                }
            };
            let (nf, nt) = (end(cf, *f), end(ct, *t));
            let fault = topo.faults.iter().find_map(|fl| match fl.site {
                Site::Branch { index, m } if index == k => Some((m, fl.z)),
                _ => None,
            });
            match fault {
                None => {
                    let y = br.admittances();
                    ends[k] = end_pair(nf, nt, y, cf, ct);
                    stamp_section(&mut trip, nf, nt, y);
                }
                Some((m, z)) => {
                    if !matches!(br.kind, BranchKind::Line) {
                        return Err(NetSimError::Event(format!(
                            "a fault inside branch {} is not supported: it is a transformer \
                             (fault one of its buses instead)",
                            br.id
                        )));
                    }
                    let p = nodes;
                    nodes += 1;
                    let part = |s: f64, y_from: C, y_to: C, tap: f64, shift: f64| Branch {
                        r_pu: br.r_pu * s,
                        x_pu: br.x_pu * s,
                        b_pu: br.b_pu * s,
                        tap,
                        shift_rad: shift,
                        y_from_pu: y_from,
                        y_to_pu: y_to,
                        ..br.clone()
                    };
                    let zero = C::default();
                    let s1 = part(m, br.y_from_pu, zero, br.tap, br.shift_rad);
                    let s2 = part(1.0 - m, zero, br.y_to_pu, 1.0, 0.0);
                    let (y1, y2) = (s1.admittances(), s2.admittances());
                    ends[k] = [
                        end_pair(nf, p, y1, cf, false)[0],
                        end_pair(p, nt, y2, false, ct)[1],
                    ];
                    stamp_section(&mut trip, nf, p, y1);
                    stamp_section(&mut trip, p, nt, y2);
                    fault_to_ground(&mut trip, &mut held, p, z);
                }
            }
        }
        for tap in taps {
            match tap.held {
                Some(v) => {
                    held.insert(tap.bus, v);
                }
                None => trip.push((tap.bus, tap.bus, tap.y)),
            }
        }
        // A bolted bus fault holds the bus at 0 V, also against a held source there.
        for fl in &topo.faults {
            if let Site::Bus(b) = fl.site {
                fault_to_ground(&mut trip, &mut held, b, fl.z);
            }
        }
        // Sum duplicates; find nodes joined to nothing (a bus whose branches are all open):
        // they are held at 0 V (de-energised).
        let mut acc: HashMap<(usize, usize), C> = HashMap::new();
        for (i, k, y) in trip {
            *acc.entry((i, k)).or_default() += y;
        }
        let mut live = vec![false; nodes];
        for (&(i, _), y) in &acc {
            if *y != C::default() {
                live[i] = true;
            }
        }
        for (i, l) in live.iter().enumerate() {
            if !l {
                held.entry(i).or_default();
            }
        }
        // Held nodes: identity rows; their columns move to the right-hand side (N20).
        let mut rhs_held = vec![C::default(); nodes];
        let mut entries: Vec<Triplet<usize, usize, C>> = Vec::with_capacity(acc.len() + nodes);
        let mut keys: Vec<_> = acc.into_iter().collect();
        keys.sort_by_key(|((i, k), _)| (*i, *k));
        let mut held_rows: HashMap<usize, Vec<(usize, C)>> = HashMap::new();
        for ((i, k), y) in keys {
            if held.contains_key(&i) {
                held_rows.entry(i).or_default().push((k, y));
                continue;
            }
            match held.get(&k) {
                Some(v) => rhs_held[i] -= y * v,
                None => entries.push(Triplet::new(i, k, y)),
            }
        }
        for (&k, &v) in &held {
            entries.push(Triplet::new(k, k, C::new(1.0, 0.0)));
            rhs_held[k] = v;
        }
        let singular = |why: String| {
            NetSimError::Network(format!(
                "the network's admittance matrix cannot be factorised ({why}): an island has no \
                 path to ground"
            ))
        };
        let mat = SparseColMat::<usize, C>::try_new_from_triplets(nodes, nodes, &entries)
            .map_err(|e| singular(format!("{e:?}")))?;
        let sym = SymbolicLu::try_new(mat.symbolic()).map_err(|e| singular(format!("{e:?}")))?;
        let lu =
            Lu::try_new_with_symbolic(sym, mat.as_ref()).map_err(|e| singular(format!("{e:?}")))?;
        let mut v_held = Mat::<C>::from_fn(nodes, 1, |r, _| rhs_held[r]);
        lu.solve_in_place(v_held.as_mut());
        let v_held: Vec<C> = (0..nodes).map(|r| v_held[(r, 0)]).collect();
        let mut ports: Vec<usize> = Vec::new();
        let port_of_tap: Vec<usize> = taps
            .iter()
            .map(|t| match ports.iter().position(|p| *p == t.bus) {
                Some(i) => i,
                None => {
                    ports.push(t.bus);
                    ports.len() - 1
                }
            })
            .collect();
        let m = ports.len();
        // Dense reduction (every port a column of Z_PP) for few ports; otherwise only the
        // ports of `column_taps` (the GFMs) get columns and sources' voltages come from one
        // sparse solve per evaluation, cheaper than an m² product once m is large.
        let dense = m <= DENSE_PORTS;
        let mut col_of_port = vec![usize::MAX; m];
        let mut col_ports: Vec<usize> = Vec::new();
        for (j, c) in col_of_port.iter_mut().enumerate() {
            if dense || column_taps.iter().any(|&t| port_of_tap[t] == j) {
                *c = col_ports.len();
                col_ports.push(j);
            }
        }
        let nc = col_ports.len();
        let mut cols = Mat::<C>::zeros(nodes, nc);
        for (c, &j) in col_ports.iter().enumerate() {
            let p = ports[j];
            if !held.contains_key(&p) {
                cols[(p, c)] = C::new(1.0, 0.0);
            }
        }
        lu.solve_in_place(cols.as_mut());
        let mut z = vec![C::default(); m * nc];
        for (i, &p) in ports.iter().enumerate() {
            for c in 0..nc {
                z[i * nc + c] = cols[(p, c)];
            }
        }
        // Column-major (port by port): the product then runs down contiguous columns.
        // Real and imaginary parts apart: the product vectorises without shuffles.
        let z_np = (dense && nodes * m <= Z_NP_MAX).then(|| {
            let (mut re, mut im) = (Vec::with_capacity(nodes * m), Vec::with_capacity(nodes * m));
            for j in 0..m {
                re.extend((0..nodes).map(|r| cols[(r, j)].re));
                im.extend((0..nodes).map(|r| cols[(r, j)].im));
            }
            [re, im]
        });
        let v0: Vec<C> = ports.iter().map(|&p| v_held[p]).collect();
        let port_held = ports.iter().map(|p| held.contains_key(p)).collect();
        let finite = |v: &C| v.re.is_finite() && v.im.is_finite();
        if !z.iter().all(finite) || !v_held.iter().all(finite) {
            return Err(singular("the solution is not finite".into()));
        }
        static BUILT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        Ok(Reduced {
            id: BUILT.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            nodes,
            lu,
            port_of_tap,
            ports,
            port_held,
            z,
            nc,
            col_of_port,
            v_held,
            v0,
            held_rows,
            z_np,
            ends,
        })
    }

    /// `Z_PP[i][j]`; port `j` must have a column (a dense reduction, or a column tap's).
    #[inline]
    pub fn z(&self, i: usize, j: usize) -> C {
        self.z[i * self.nc + self.col_of_port[j]]
    }

    /// Port voltages for port injections `inj` (N20): `v0 + Z_PP·inj`, by the dense product
    /// or one sparse solve.
    pub fn port_voltages(&self, inj: &[C]) -> Vec<C> {
        let m = self.ports.len();
        if self.nc == m {
            return (0..m)
                .map(|i| self.v0[i] + dot(&self.z[i * m..(i + 1) * m], inj))
                .collect();
        }
        let rhs = self.solve_injections(inj);
        self.ports
            .iter()
            .map(|&p| self.v_held[p] + rhs[(p, 0)])
            .collect()
    }

    /// The node voltages due to the port injections alone: one sparse solve (a held port's
    /// row is the identity with its held value: no injection there).
    fn solve_injections(&self, inj: &[C]) -> Mat<C> {
        let mut rhs = Mat::<C>::zeros(self.nodes, 1);
        for (j, &p) in self.ports.iter().enumerate() {
            if !self.port_held[j] {
                rhs[(p, 0)] += inj[j];
            }
        }
        self.lu.solve_in_place(rhs.as_mut());
        rhs
    }

    /// Node `n`'s voltage for port injections `i_port` from `Z_NP` (the same sums as
    /// [`Reduced::node_voltages`], to the bit), if `Z_NP` is kept.
    #[inline]
    pub fn node_voltage(&self, n: usize, i_port: &[C]) -> Option<C> {
        let [re, im] = self.z_np.as_ref()?;
        let mut acc = C::default();
        for (j, i) in i_port[..self.ports.len()].iter().enumerate() {
            let k = j * self.nodes + n;
            acc += C::new(re[k], im[k]) * i;
        }
        Some(self.v_held[n] + acc)
    }

    /// Every node's voltage for port injections `i_port` (N20 on all nodes): one solve.
    pub fn node_voltages(&self, i_port: &[C]) -> Vec<C> {
        let mut v = Vec::new();
        self.node_voltages_into(i_port, &mut v, &mut Vec::new());
        v
    }

    /// [`Reduced::node_voltages`] into `out`, with `scratch` for the sums (buffers reused
    /// from instant to instant: no allocation once they have grown).
    pub fn node_voltages_into(&self, i_port: &[C], out: &mut Vec<C>, scratch: &mut Vec<f64>) {
        let m = self.ports.len();
        out.clear();
        if let Some([re, im]) = &self.z_np {
            // Held ports' columns are zero (their rows are identities with no injection).
            // Column by column, each node's sum in port order (as a row's dot product would
            // be, and with a complex product's operations: the same value to the bit): the
            // inner loop has no carried dependency and vectorises.
            let n = self.nodes;
            scratch.clear();
            scratch.resize(2 * n, 0.0);
            let (vr, vi) = scratch.split_at_mut(n);
            for ((cr, ci), i) in re.chunks_exact(n).zip(im.chunks_exact(n)).zip(&i_port[..m]) {
                for (((vr, vi), zr), zi) in vr.iter_mut().zip(vi.iter_mut()).zip(cr).zip(ci) {
                    *vr += zr * i.re - zi * i.im;
                    *vi += zr * i.im + zi * i.re;
                }
            }
            out.extend(
                self.v_held
                    .iter()
                    .zip(vr.iter().zip(vi.iter()))
                    .map(|(h, (r, i))| h + C::new(*r, *i)),
            );
            return;
        }
        let rhs = self.solve_injections(i_port);
        out.extend((0..self.nodes).map(|r| self.v_held[r] + rhs[(r, 0)]));
    }
}

impl Reduced {
    /// The current a held node supplies to the network (N20): `Σ_k Y_ik V_k` over its row.
    pub fn held_current(&self, node: usize, v: &[C]) -> C {
        self.held_rows
            .get(&node)
            .map_or(C::default(), |row| row.iter().map(|(k, y)| y * v[*k]).sum())
    }
}

/// `Σ a_k b_k`.
#[inline]
fn dot(a: &[C], b: &[C]) -> C {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A fault to ground at `node` through `z` (0: bolted — the node is held at 0 V).
fn fault_to_ground(
    trip: &mut Vec<(usize, usize, C)>,
    held: &mut HashMap<usize, C>,
    node: usize,
    z: C,
) {
    if z == C::default() {
        held.insert(node, C::default());
    } else {
        trip.push((node, node, C::new(1.0, 0.0) / z));
    }
}
