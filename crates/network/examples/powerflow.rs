//! Solve the power flow of a network file and print its buses:
//! `cargo run -p gfmswing-network --example powerflow -- FILE [--q-limits] [--dyr FILE]`
//! (`.raw`, `.m`, or `.toml` with a `[network]` table).

use std::path::Path;

use gfmswing_network::{dyr, inline, matpower, raw, read_file, solve, Options, Read};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.first() else {
        eprintln!("usage: powerflow FILE [--q-limits] [--dyr FILE]");
        std::process::exit(2);
    };
    let path = Path::new(file);
    let read = match path.extension().and_then(|e| e.to_str()) {
        Some("m") => read_file(path, matpower::parse),
        Some("toml") => read_file(path, inline::parse),
        _ => read_file(path, raw::parse),
    };
    let Read { network, warnings } = read.unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(e.exit_code());
    });
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if let Some(i) = args.iter().position(|a| a == "--dyr") {
        let d = read_file(Path::new(&args[i + 1]), dyr::parse).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(e.exit_code());
        });
        for u in &d.unsupported {
            eprintln!(
                "{}:{}: unsupported model {} at {}",
                d.file, u.line, u.model, u.machine
            );
        }
        match d.classical_machines(&network) {
            Ok(m) => eprintln!("{} classical machines", m.len()),
            Err(e) => eprintln!("{e}"),
        }
    }
    let opts = Options {
        enforce_q_limits: args.iter().any(|a| a == "--q-limits"),
        ..Options::default()
    };
    let sol = solve(&network, &opts).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(e.exit_code());
    });
    println!("bus,v_pu,angle_deg");
    for (i, b) in network.buses.iter().enumerate() {
        println!(
            "{},{:.9},{:.9}",
            b.number,
            sol.vm_pu[i],
            sol.va_rad[i].to_degrees()
        );
    }
    eprintln!(
        "{} buses, {} iterations, mismatch {:.1e} pu, switched to PQ: {:?}",
        network.buses.len(),
        sol.iterations,
        sol.mismatch_pu,
        sol.switched_to_pq
    );
}
