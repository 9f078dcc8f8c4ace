//! The network model: buses, loads, shunts, generators and branches, every quantity in
//! per unit on the system base `sbase_mva` (angles in radians) — whatever the file's units.
//!
//! Devices are identified as PSS/E does: a bus by its number, a generator or load by
//! `(bus, id)` ([`DeviceId`], written `BUS:ID`), a branch by `(from, to, ckt)`
//! ([`BranchId`]). Later work hangs dynamic devices on [`DeviceId`]s and relays on branch
//! ends ([`BranchEnd`]).

use std::collections::HashMap;
use std::fmt;

use num_complex::Complex64;

/// How the power flow treats a bus (RAW `IDE`, MATPOWER `BUS_TYPE`: 1 PQ, 2 PV, 3 slack,
/// 4 isolated).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BusKind {
    /// Load bus: P and Q given.
    Pq,
    /// Generator bus: P and |V| given.
    Pv,
    /// Reference bus: |V| and angle given.
    Slack,
    /// Out of service: not in the power flow; branches to it are left out.
    Isolated,
}

impl BusKind {
    /// The code used by both RAW (`IDE`) and MATPOWER (`BUS_TYPE`).
    pub fn from_code(code: i64) -> Option<BusKind> {
        match code {
            1 => Some(BusKind::Pq),
            2 => Some(BusKind::Pv),
            3 => Some(BusKind::Slack),
            4 => Some(BusKind::Isolated),
            _ => None,
        }
    }

    /// The file spelling (TOML `type`).
    pub fn name(self) -> &'static str {
        match self {
            BusKind::Pq => "pq",
            BusKind::Pv => "pv",
            BusKind::Slack => "slack",
            BusKind::Isolated => "isolated",
        }
    }

    pub fn parse(s: &str) -> Option<BusKind> {
        [BusKind::Pq, BusKind::Pv, BusKind::Slack, BusKind::Isolated]
            .into_iter()
            .find(|k| k.name() == s)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Bus {
    /// The bus number of the file (RAW `I`, MATPOWER `BUS_I`).
    pub number: u32,
    pub name: String,
    pub kind: BusKind,
    pub base_kv: f64,
    pub area: u32,
    /// Voltage magnitude of the file (the power flow's starting point at PQ buses).
    pub vm_pu: f64,
    /// Voltage angle of the file, radians.
    pub va_rad: f64,
}

/// A generator, load or shunt: `BUS:ID` as in the RAW file.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DeviceId {
    pub bus: u32,
    pub id: String,
}

impl fmt::Display for DeviceId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.bus, self.id)
    }
}

/// A load: constant power `p + jq`, plus constant-current (`ip + j iq`, the power drawn at
/// 1 pu, scaling with |V|) and constant-admittance (`yp + j yq`, the power drawn at 1 pu,
/// scaling with |V|²) parts as in PSS/E (eq. N5); every `q` is > 0 for an inductive load
/// (the RAW reader negates PSS/E's `YQ`, which is a susceptance). MATPOWER and TOML loads
/// have only the constant-power part.
#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    pub id: DeviceId,
    pub in_service: bool,
    pub p_pu: f64,
    pub q_pu: f64,
    pub ip_pu: f64,
    pub iq_pu: f64,
    pub yp_pu: f64,
    pub yq_pu: f64,
}

/// A fixed shunt: admittance `g + jb` in pu (the power it takes at 1 pu is `g − jb`...
/// i.e. `b > 0` is capacitive, as in PSS/E `BL` and MATPOWER `BS`).
#[derive(Debug, Clone, PartialEq)]
pub struct Shunt {
    pub id: DeviceId,
    pub in_service: bool,
    pub g_pu: f64,
    pub b_pu: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Generator {
    pub id: DeviceId,
    pub in_service: bool,
    pub p_pu: f64,
    pub q_pu: f64,
    /// Reactive limits on the system base (±∞ when the file has none).
    pub q_max_pu: f64,
    pub q_min_pu: f64,
    /// Voltage set point at its own bus (remote regulation is not modelled).
    pub v_set_pu: f64,
    /// The machine's own base, MVA (RAW `MBASE`, MATPOWER `MBASE`).
    pub mbase_mva: f64,
    /// Source impedance `ZR + jZX` on `mbase_mva` (RAW `ZSORCE`); `None` when the file has
    /// none (MATPOWER). The classical machine's X′d is its imaginary part (PSS/E).
    pub zsource_mbase: Option<Complex64>,
}

/// A branch: `(from, to, ckt)`. Transformers from RAW files keep their winding 1 bus as
/// `from`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BranchId {
    pub from: u32,
    pub to: u32,
    pub ckt: String,
}

impl fmt::Display for BranchId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}-{} '{}'", self.from, self.to, self.ckt)
    }
}

/// One end of a branch, where later work places relays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BranchEnd {
    From,
    To,
}

/// What a branch came from; the π model is the same for all (eq. N2).
#[derive(Debug, Clone, PartialEq)]
pub enum BranchKind {
    Line,
    /// A two-winding transformer, or one winding of a three-winding transformer (`from` is
    /// the winding's bus, `to` the star point).
    Transformer {
        three_winding: Option<ThreeWindingId>,
    },
}

/// The record a star-point branch belongs to: `(I, J, K, CKT)` of the RAW file.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ThreeWindingId {
    pub buses: [u32; 3],
    pub ckt: String,
    /// 1, 2 or 3.
    pub winding: u8,
}

/// The standard π branch (eq. N2) on the system base: series `r + jx`, total charging `b`
/// split half to each end inside the tap, an ideal transformer of ratio `tap·e^{j shift}`
/// at the `from` end, and terminal shunts outside it (RAW line shunts `GI+jBI`, `GJ+jBJ`,
/// and a transformer's magnetising admittance at its winding 1 bus).
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    pub id: BranchId,
    pub kind: BranchKind,
    pub in_service: bool,
    pub r_pu: f64,
    pub x_pu: f64,
    pub b_pu: f64,
    /// Off-nominal ratio at the from end (1 for a line).
    pub tap: f64,
    /// Phase shift, radians: the from-end voltage leads by it.
    pub shift_rad: f64,
    pub y_from_pu: Complex64,
    pub y_to_pu: Complex64,
}

impl Branch {
    /// The four entries of the branch's 2×2 admittance matrix `[[ff, ft], [tf, tt]]`
    /// (eq. N2).
    pub fn admittances(&self) -> [Complex64; 4] {
        let ys = Complex64::new(1.0, 0.0) / Complex64::new(self.r_pu, self.x_pu);
        let half = Complex64::new(0.0, self.b_pu / 2.0);
        let tau = Complex64::from_polar(self.tap, self.shift_rad);
        let ytt = ys + half;
        let yff = ytt / (self.tap * self.tap) + self.y_from_pu;
        let yft = -ys / tau.conj();
        let ytf = -ys / tau;
        [yff, yft, ytf, ytt + self.y_to_pu]
    }
}

/// A network on one system base. Build it with a reader (the modules `raw`,
/// `matpower`, `inline`) or by hand, then [`Network::check`] it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Network {
    pub sbase_mva: f64,
    /// Nominal frequency when the file gives one (RAW `BASFRQ`).
    pub f_nominal_hz: Option<f64>,
    pub buses: Vec<Bus>,
    pub loads: Vec<Load>,
    pub shunts: Vec<Shunt>,
    pub generators: Vec<Generator>,
    pub branches: Vec<Branch>,
}

impl Network {
    /// Bus number → index into `buses`.
    pub fn bus_index(&self) -> HashMap<u32, usize> {
        self.buses
            .iter()
            .enumerate()
            .map(|(i, b)| (b.number, i))
            .collect()
    }

    pub fn generator(&self, id: &DeviceId) -> Option<&Generator> {
        self.generators.iter().find(|g| &g.id == id)
    }

    pub fn branch(&self, id: &BranchId) -> Option<&Branch> {
        self.branches.iter().find(|b| &b.id == id)
    }

    /// Every device and branch names a bus that exists; bus numbers, device ids and branch
    /// ids are unique; values are finite; no branch has zero series impedance or tap.
    pub fn check(&self) -> Result<(), crate::NetworkError> {
        let err = |m: String| Err(crate::NetworkError::Topology(m));
        if !(self.sbase_mva.is_finite() && self.sbase_mva > 0.0) {
            return err(format!("system base {} MVA must be > 0", self.sbase_mva));
        }
        let idx = self.bus_index();
        if idx.len() != self.buses.len() {
            let mut seen = std::collections::HashSet::new();
            let dup = self
                .buses
                .iter()
                .find(|b| !seen.insert(b.number))
                .map(|b| b.number);
            return err(format!("bus {} is defined twice", dup.unwrap_or(0)));
        }
        for b in &self.buses {
            if !(b.vm_pu.is_finite() && b.va_rad.is_finite() && b.base_kv.is_finite()) {
                return err(format!(
                    "bus {}: voltage or base kV is not finite",
                    b.number
                ));
            }
        }
        let mut ids = std::collections::HashSet::new();
        for (what, id) in self
            .loads
            .iter()
            .map(|l| ("load", &l.id))
            .chain(self.shunts.iter().map(|s| ("shunt", &s.id)))
            .chain(self.generators.iter().map(|g| ("generator", &g.id)))
        {
            if !idx.contains_key(&id.bus) {
                return err(format!(
                    "{what} {id} is at bus {}, which does not exist",
                    id.bus
                ));
            }
            if !ids.insert((what, id)) {
                return err(format!("{what} {id} is defined twice"));
            }
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        for l in &self.loads {
            if !finite(&[l.p_pu, l.q_pu, l.ip_pu, l.iq_pu, l.yp_pu, l.yq_pu]) {
                return err(format!("load {}: a power is not finite", l.id));
            }
        }
        for s in &self.shunts {
            if !finite(&[s.g_pu, s.b_pu]) {
                return err(format!("shunt {}: admittance is not finite", s.id));
            }
        }
        for g in &self.generators {
            if !finite(&[g.p_pu, g.q_pu, g.v_set_pu, g.mbase_mva])
                || g.q_max_pu.is_nan()
                || g.q_min_pu.is_nan()
            {
                return err(format!("generator {}: a value is not finite", g.id));
            }
            if g.q_min_pu > g.q_max_pu {
                return err(format!(
                    "generator {}: Q min {} pu > Q max {} pu",
                    g.id, g.q_min_pu, g.q_max_pu
                ));
            }
        }
        let mut bids = std::collections::HashSet::new();
        for br in &self.branches {
            for end in [br.id.from, br.id.to] {
                if !idx.contains_key(&end) {
                    return err(format!(
                        "branch {} ends at bus {end}, which does not exist",
                        br.id
                    ));
                }
            }
            if br.id.from == br.id.to {
                return err(format!("branch {} starts and ends at the same bus", br.id));
            }
            if !bids.insert(&br.id) {
                return err(format!("branch {} is defined twice", br.id));
            }
            if !finite(&[br.r_pu, br.x_pu, br.b_pu, br.tap, br.shift_rad])
                || !finite(&[
                    br.y_from_pu.re,
                    br.y_from_pu.im,
                    br.y_to_pu.re,
                    br.y_to_pu.im,
                ])
            {
                return err(format!("branch {}: a parameter is not finite", br.id));
            }
            if br.r_pu == 0.0 && br.x_pu == 0.0 {
                return err(format!(
                    "branch {}: zero series impedance (r = x = 0) is not supported",
                    br.id
                ));
            }
            if br.tap <= 0.0 {
                return err(format!(
                    "branch {}: tap ratio {} must be > 0",
                    br.id, br.tap
                ));
            }
        }
        Ok(())
    }
}
