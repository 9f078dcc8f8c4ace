//! Fuzz the COMTRADE `.cfg`, `.dat` and `.cff` parsers: none may panic, loop without end or
//! allocate more than the input implies.
//!
//! Input layout: byte 0 selects what is parsed, the rest is the file(s):
//! * `0`: the rest is a `.cfg`;
//! * `1`: bytes 1–2 are the `.cfg` length L (little-endian), then L bytes of `.cfg`, then
//!   the `.dat` (parsed against the `.cfg` when it parses, all channels and a selection),
//!   then the sample times;
//! * otherwise: the rest is a `.cff`.
#![no_main]

use gfmswing_comtrade::{
    parse_cff, parse_cfg, parse_dat, read_cff, read_cfg, read_dat, write_cfg, write_dat,
    ParseOptions, ReadOptions,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    match mode {
        0 => {
            if let Ok(cfg) = parse_cfg("fuzz.cfg", rest) {
                let _ = write_cfg(&cfg);
            }
            if let Ok(p) = read_cfg("fuzz.cfg", rest, &ParseOptions::default()) {
                let _ = write_cfg(&p.value);
            }
        }
        1 => {
            let len = rest
                .get(..2)
                .map_or(0, |b| u16::from_le_bytes([b[0], b[1]]) as usize);
            let body = rest.get(2..).unwrap_or(&[]);
            let (cfg, dat) = body.split_at(len.min(body.len()));
            if let Ok(cfg) = parse_cfg("fuzz.cfg", cfg) {
                for opts in [
                    ReadOptions::default(),
                    ReadOptions {
                        analog: Some(vec![0, 3]),
                        status: false,
                    },
                ] {
                    if let Ok(d) = parse_dat(&cfg, "fuzz.dat", dat, &opts) {
                        let _ = d.sample_times(&cfg, "fuzz.dat");
                        if opts.status {
                            let _ = write_dat(&cfg, &d);
                        }
                    }
                }
            }
            // The lenient readers, on the same bytes.
            if let Ok(p) = read_cfg("fuzz.cfg", cfg, &ParseOptions::default()) {
                let opts = ReadOptions::default();
                if let Ok(d) = read_dat(&p.value, "fuzz.dat", dat, &opts, &ParseOptions::default())
                {
                    let _ = d.value.sample_times(&p.value, "fuzz.dat");
                }
            }
        }
        _ => {
            let _ = read_cff(
                "fuzz.cff",
                rest,
                &ReadOptions::default(),
                &ParseOptions::default(),
            );
            if let Ok(c) = parse_cff("fuzz.cff", rest, &ReadOptions::default()) {
                let _ = c.data.sample_times(&c.cfg, "fuzz.cff");
            }
        }
    }
});
