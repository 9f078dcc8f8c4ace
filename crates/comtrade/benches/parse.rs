//! Parsing speed, on bytes in memory (no file system).
//!
//! * `hostile` — the inputs of `tests/comtrade_regressions.rs` whose headers declare far more
//!   than the file holds (a billion channels, `nrates` and `endsamp` of 2⁶⁴ − 1) or that hold
//!   a megabyte-long line. Each is refused after reading the bytes that are there, so each
//!   takes about as long as reading its own size; a parser that looped or allocated by the
//!   declared counts would show here as seconds, or never finish.
//! * `dat` — decoding a 10 000-sample record of six analog and eight status channels in each
//!   data format, and `cfg` its configuration.
//!
//! Run: `cargo bench -p gfmswing-comtrade --bench parse`.

use std::f64::consts::PI;

use divan::counter::BytesCount;
use divan::{black_box, Bencher};
use gfmswing_comtrade::*;

fn main() {
    divan::main();
}

const HEAD: &str = "S,D,2013\n";

fn cfg_with(end: &str, ft: &str) -> Config {
    let text = format!(
        "{HEAD}1,1A,0D\n1,VA,A,,V,1,0,0,-1,1,1,1,P\n50\n1\n1000,{end}\n\
         01/01/2000,00:00:00.000000\n01/01/2000,00:00:00.000000\n{ft}\n1\n"
    );
    parse_cfg("r.cfg", text.as_bytes()).unwrap()
}

mod hostile {
    use super::*;

    #[divan::bench]
    fn billion_channels_declared(bencher: Bencher) {
        let text = format!("{HEAD}2000000000,1000000000A,1000000000D\n");
        bencher.bench(|| parse_cfg("r.cfg", black_box(text.as_bytes())).unwrap_err());
    }

    #[divan::bench]
    fn nrates_u64_max(bencher: Bencher) {
        let text = format!(
            "{HEAD}1,1A,0D\n1,VA,A,,V,1,0,0,-1,1,1,1,P\n50\n18446744073709551615\n1000,1\n"
        );
        bencher.bench(|| parse_cfg("r.cfg", black_box(text.as_bytes())).unwrap_err());
    }

    #[divan::bench(args = ["ASCII", "BINARY", "BINARY32", "FLOAT32"])]
    fn endsamp_u64_max(bencher: Bencher, ft: &str) {
        let cfg = cfg_with("18446744073709551615", ft);
        bencher.bench(|| {
            parse_dat(
                &cfg,
                "r.dat",
                black_box(b"1,0,1\n"),
                &ReadOptions::default(),
            )
            .unwrap_err()
        });
    }

    #[divan::bench]
    fn megabyte_of_commas_cfg(bencher: Bencher) {
        let mut b = vec![b','; 1 << 20];
        b.extend_from_slice(b"\n\xff\xfe\x00\x00,2A,0D\n");
        bencher
            .counter(BytesCount::of_slice(&b))
            .bench(|| parse_cfg("r.cfg", black_box(&b)).unwrap_err());
    }

    #[divan::bench]
    fn megabyte_field_dat(bencher: Bencher) {
        let cfg = cfg_with("1", "ASCII");
        let mut dat = b"1,0,".to_vec();
        dat.extend(std::iter::repeat_n(b'9', 1 << 20));
        bencher.counter(BytesCount::of_slice(&dat)).bench(|| {
            parse_dat(&cfg, "r.dat", black_box(&dat), &ReadOptions::default()).unwrap_err()
        });
    }
}

const SAMPLES: usize = 10_000;

/// A 2013 record at 4 kHz: three voltages, three currents, eight status channels.
fn record(format: DataFormat) -> (Config, Data) {
    let analog: Vec<Vec<f64>> = (0..6)
        .map(|c| {
            let amp = if c < 3 { 326_598.6 } else { 1_250.0 };
            (0..SAMPLES)
                .map(|k| {
                    amp * (2.0 * PI * 50.0 * k as f64 / 4000.0 - c as f64 * 2.0 * PI / 3.0).cos()
                })
                .collect()
        })
        .collect();
    let channels = analog
        .iter()
        .enumerate()
        .map(|(c, col)| {
            let s = Scale::fit(col, format);
            let (id, unit) = if c < 3 { ("V", "V") } else { ("I", "A") };
            AnalogChannel {
                a: s.a,
                b: s.b,
                min: s.min,
                max: s.max,
                ..AnalogChannel::primary_values(
                    c as u32 + 1,
                    &format!("{id}{}", ["A", "B", "C"][c % 3]),
                    ["A", "B", "C"][c % 3],
                    unit,
                )
            }
        })
        .collect();
    let status = (0..8)
        .map(|d| StatusChannel {
            index: d + 1,
            id: format!("D{}", d + 1),
            phase: String::new(),
            ccbm: String::new(),
            normal: false,
        })
        .collect();
    let status_data = (0..8)
        .map(|d| (0..SAMPLES).map(|k| (k >> (d + 4)) % 2 == 1).collect())
        .collect();
    let (timestamps, time_multiplier) = uniform_timestamps(SAMPLES, 4000.0, 1e-6);
    let start = Timestamp {
        year: 2000,
        month: 1,
        day: 1,
        ..Timestamp::default()
    };
    let cfg = Config {
        station_name: "BENCH".into(),
        rec_dev_id: "REC".into(),
        revision: Revision::R2013,
        analog: channels,
        status,
        line_frequency_hz: 50.0,
        sample_rates: vec![SampleRate {
            rate_hz: 4000.0,
            end_sample: SAMPLES as u64,
        }],
        start,
        trigger: start,
        format,
        time_multiplier,
        time_info: Some(TimeInfo::default()),
    };
    let data = Data {
        timestamps,
        analog,
        status: status_data,
    };
    (cfg, data)
}

#[divan::bench(args = ["ASCII", "BINARY", "BINARY32", "FLOAT32"])]
fn dat(bencher: Bencher, format: &str) {
    let (cfg, data) = record(DataFormat::from_name(format).unwrap());
    let bytes = write_dat(&cfg, &data).unwrap();
    bencher.counter(BytesCount::of_slice(&bytes)).bench(|| {
        let d = parse_dat(&cfg, "r.dat", black_box(&bytes), &ReadOptions::default()).unwrap();
        assert_eq!(d.len(), SAMPLES);
        d
    });
}

#[divan::bench]
fn cfg(bencher: Bencher) {
    let text = write_cfg(&record(DataFormat::Binary32).0).unwrap();
    bencher.bench(|| parse_cfg("r.cfg", black_box(text.as_bytes())).unwrap());
}
