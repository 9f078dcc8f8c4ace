//! PSS/E DYR files: dynamic model records `BUS 'MODEL' ID p1 p2 … /`, which may span lines
//! and end with `/`. `GENCLS` (the classical machine) is read; every other model is kept
//! in [`Dyr::unsupported`] with its bus, id and line, for the caller to refuse
//! ([`Dyr::refuse_unsupported`]) or ignore.

use crate::model::{DeviceId, Network};
use crate::text::tokens;
use crate::{NetworkError, RecordError};

/// `IBUS 'GENCLS' ID H D /`: H (s) and D (pu power per pu speed) on the machine base.
#[derive(Debug, Clone, PartialEq)]
pub struct Gencls {
    pub machine: DeviceId,
    pub h_s: f64,
    pub d_pu: f64,
    pub line: usize,
}

/// A record of a model this program does not read.
#[derive(Debug, Clone, PartialEq)]
pub struct Unsupported {
    pub model: String,
    pub machine: DeviceId,
    pub line: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Dyr {
    pub file: String,
    pub gencls: Vec<Gencls>,
    pub unsupported: Vec<Unsupported>,
}

impl Dyr {
    /// An error naming the first unsupported record (model, bus, id, line), if any.
    pub fn refuse_unsupported(&self) -> Result<(), NetworkError> {
        match self.unsupported.first() {
            None => Ok(()),
            Some(u) => Err(NetworkError::Unsupported {
                file: self.file.clone(),
                line: u.line,
                record: format!("'{}' record of machine {}", u.model, u.machine),
                message: format!(
                    "dynamic model {} is not supported (supported: GENCLS){}",
                    u.model,
                    if self.unsupported.len() > 1 {
                        format!(
                            "; {} more unsupported records follow",
                            self.unsupported.len() - 1
                        )
                    } else {
                        String::new()
                    }
                ),
            }),
        }
    }

    /// The classical machines of the GENCLS records, each matched to its generator in `net`
    /// (eq. N13): X′d is the generator's `ZX` (ZSORCE, on MBASE), as PSS/E takes it.
    pub fn classical_machines(&self, net: &Network) -> Result<Vec<ClassicalMachine>, NetworkError> {
        let mut out: Vec<ClassicalMachine> = Vec::with_capacity(self.gencls.len());
        for g in &self.gencls {
            let err = |message: String| NetworkError::Unsupported {
                file: self.file.clone(),
                line: g.line,
                record: format!("'GENCLS' record of machine {}", g.machine),
                message,
            };
            if out.iter().any(|m| m.machine == g.machine) {
                return Err(err("a second dynamic model for the same machine".into()));
            }
            let gen = net
                .generator(&g.machine)
                .ok_or_else(|| err(format!("no generator {} in the network", g.machine)))?;
            let z = gen.zsource_mbase.ok_or_else(|| {
                err(format!(
                    "generator {} has no source impedance (ZSORCE); GENCLS takes X'd from it \
                     (read the network from a RAW file)",
                    g.machine
                ))
            })?;
            if z.im <= 0.0 {
                return Err(err(format!(
                    "generator {}: X'd = ZX = {} pu must be > 0",
                    g.machine, z.im
                )));
            }
            out.push(ClassicalMachine {
                machine: g.machine.clone(),
                mbase_mva: gen.mbase_mva,
                h_s: g.h_s,
                d_pu: g.d_pu,
                r_a_pu: z.re,
                x_d_prime_pu: z.im,
            });
        }
        Ok(out)
    }
}

/// A classical machine, E′ behind jX′d (eq. N13), every value on its own `mbase_mva`;
/// [`ClassicalMachine::on_system_base`] converts.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassicalMachine {
    pub machine: DeviceId,
    pub mbase_mva: f64,
    pub h_s: f64,
    pub d_pu: f64,
    /// `ZR` of ZSORCE.
    pub r_a_pu: f64,
    /// `ZX` of ZSORCE.
    pub x_d_prime_pu: f64,
}

impl ClassicalMachine {
    /// `(H, D, R_a, X′d)` on the system base `sbase_mva` (eq. N14):
    /// H·MBASE/SBASE, D·MBASE/SBASE, z·SBASE/MBASE.
    pub fn on_system_base(&self, sbase_mva: f64) -> (f64, f64, f64, f64) {
        let k = self.mbase_mva / sbase_mva;
        (
            self.h_s * k,
            self.d_pu * k,
            self.r_a_pu / k,
            self.x_d_prime_pu / k,
        )
    }
}

/// Read a DYR file from `text` (named `file` in messages).
pub fn parse(text: &str, file: &str) -> Result<Dyr, NetworkError> {
    let mut dyr = Dyr {
        file: file.into(),
        gencls: Vec::new(),
        unsupported: Vec::new(),
    };
    let mut fields: Vec<Option<String>> = Vec::new();
    let mut start = 0;
    for (k, line) in text.lines().enumerate() {
        let t = tokens(line);
        crate::text::quotes_closed(file, k + 1, "DYR record", line)?;
        if fields.is_empty() && t.fields.is_empty() && !t.slash {
            continue;
        }
        if fields.is_empty() {
            start = k + 1;
        }
        fields.extend(t.fields);
        if t.slash {
            if !fields.is_empty() {
                record(&mut dyr, file, start, &fields)?;
            }
            fields.clear();
        }
    }
    if !fields.is_empty() {
        return Err(NetworkError::from(RecordError {
            file: file.into(),
            line: start,
            record: "dynamic record".into(),
            field: "/".into(),
            value: String::new(),
            message: "the file ends before the record's closing `/`".into(),
            allowed: String::new(),
        }));
    }
    Ok(dyr)
}

fn record(
    dyr: &mut Dyr,
    file: &str,
    line: usize,
    f: &[Option<String>],
) -> Result<(), NetworkError> {
    let get = |i: usize| f.get(i).and_then(|x| x.as_deref()).unwrap_or("").trim();
    let err = |record: String, field: &str, value: &str, message: &str, allowed: &str| {
        NetworkError::from(RecordError {
            file: file.into(),
            line,
            record,
            field: field.into(),
            value: value.into(),
            message: message.into(),
            allowed: allowed.into(),
        })
    };
    let bus: u32 = get(0)
        .parse::<i64>()
        .ok()
        .filter(|b| (1..=999_997).contains(b))
        .map(|b| b as u32)
        .ok_or_else(|| {
            err(
                "dynamic record".into(),
                "IBUS",
                get(0),
                "not a bus number",
                "1 to 999997",
            )
        })?;
    let model = get(1).to_ascii_uppercase();
    if model.is_empty() {
        return Err(err(
            format!("dynamic record at bus {bus}"),
            "model name",
            "",
            "missing",
            "a quoted model name",
        ));
    }
    let id = if get(2).is_empty() {
        "1".to_string()
    } else {
        get(2).to_string()
    };
    let machine = DeviceId { bus, id };
    if model != "GENCLS" {
        dyr.unsupported.push(Unsupported {
            model,
            machine,
            line,
        });
        return Ok(());
    }
    let record = format!("'GENCLS' record of machine {machine}");
    let num = |i: usize, name: &str| -> Result<f64, NetworkError> {
        let s = get(i);
        if s.is_empty() {
            return Err(err(record.clone(), name, "", "missing", "a number"));
        }
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| err(record.clone(), name, s, "not a finite number", ""))
    };
    let h = num(3, "H")?;
    if h < 0.0 {
        return Err(err(
            record,
            "H",
            &h.to_string(),
            "out of range",
            ">= 0 s (0: an infinite bus in PSS/E)",
        ));
    }
    let d = num(4, "D")?;
    if f.len() > 5 {
        return Err(err(
            record,
            "",
            &format!("{} fields", f.len()),
            "too many parameters",
            "IBUS 'GENCLS' ID H D /",
        ));
    }
    dyr.gencls.push(Gencls {
        machine,
        h_s: h,
        d_pu: d,
        line,
    });
    Ok(())
}
