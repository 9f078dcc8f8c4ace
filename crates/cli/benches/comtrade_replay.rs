//! `gfmswing replay` on a one-hour, six-channel, 4 kHz COMTRADE record (14.4 million
//! samples per channel; issue target: under 5 s on one core), in BINARY32, FLOAT32 and
//! ASCII. Each iteration reads the .cfg and .dat from disk, maps the channels, converts to
//! per unit, runs the relay's sampled front end (resampling 4 kHz to its 1 kHz) and logic,
//! and writes events.csv, summary.json and the R-X figure.
//!
//! The record: a slow pole-slipping swing seen from the relay (the impedance sweeps the line
//! X = 0.3 pu from R = +2 to −2 pu every second), 400 kV / 100 MVA primary values.
//!
//! Run: `CARGO_TARGET_DIR=/work/comtrade-target cargo bench -p gfmswing --bench comtrade_replay`
//! (writes about 2 GB of temporary files; `taskset -c 0` pins it to one core).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use divan::Bencher;
use gfmswing::commands::replay_and_write;
use gfmswing_comtrade::{
    uniform_timestamps, write_cfg, write_dat, Config, Data, DataFormat, Revision, SampleRate,
    TimeInfo,
};
use gfmswing_relay::phasors_to_samples;
use gfmswing_store::comtrade_io::{bus_b_analog, EPOCH};
use gfmswing_study::export::Bases;
use num_complex::Complex64;

fn main() {
    divan::main();
    // The records are gigabytes: remove them (a static is never dropped by itself).
    let records = RECORDS.lock().ok().and_then(|mut g| g.take());
    drop(records);
}

const SECONDS: f64 = 3600.0;
const RATE_HZ: f64 = 4000.0;

struct Records {
    _dir: tempfile::TempDir,
    paths: Vec<(DataFormat, PathBuf)>,
    out: PathBuf,
}

fn write_record(dir: &Path, format: DataFormat) -> PathBuf {
    let h = 1e-3;
    let n = (SECONDS / h).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
    let i = vec![Complex64::from_polar(1.0, -0.3); n];
    let v: Vec<Complex64> = t
        .iter()
        .zip(&i)
        .map(|(&t, &i)| Complex64::new(2.0 - 4.0 * (t - t.floor()), 0.3) * i)
        .collect();
    let rec = phasors_to_samples(&t, &v, &i, 50.0, (RATE_HZ / 50.0) as u32);
    drop((t, v, i));
    let len = rec.len();
    let b = Bases {
        base_kv: 400.0,
        base_mva: 100.0,
    };
    let (channels, analog) = bus_b_analog(&rec, b, format, 1.0, 1.0);
    drop(rec);
    let (timestamps, time_multiplier) = uniform_timestamps(len, RATE_HZ, 1e-6);
    let cfg = Config {
        station_name: "BENCH".into(),
        rec_dev_id: "SWING".into(),
        revision: Revision::R2013,
        analog: channels,
        status: Vec::new(),
        line_frequency_hz: 50.0,
        sample_rates: vec![SampleRate {
            rate_hz: RATE_HZ,
            end_sample: len as u64,
        }],
        start: EPOCH,
        trigger: EPOCH,
        format,
        time_multiplier,
        time_info: Some(TimeInfo::default()),
    };
    let data = Data {
        timestamps,
        analog,
        status: Vec::new(),
    };
    let stem = dir.join(format!("hour-{}", format.name().to_lowercase()));
    std::fs::write(stem.with_extension("dat"), write_dat(&cfg, &data).unwrap()).unwrap();
    std::fs::write(stem.with_extension("cfg"), write_cfg(&cfg).unwrap()).unwrap();
    stem.with_extension("cfg")
}

static RECORDS: Mutex<Option<Records>> = Mutex::new(None);

/// The record of `format` (all three are written on first use) and the output folder.
fn record(format: &str) -> (PathBuf, PathBuf) {
    let mut g = RECORDS.lock().unwrap();
    let r = g.get_or_insert_with(|| {
        let dir = tempfile::tempdir().unwrap();
        let paths = [DataFormat::Binary32, DataFormat::Float32, DataFormat::Ascii]
            .into_iter()
            .map(|f| (f, write_record(dir.path(), f)))
            .collect();
        Records {
            out: dir.path().join("out"),
            _dir: dir,
            paths,
        }
    });
    let path = r
        .paths
        .iter()
        .find(|(f, _)| f.name() == format)
        .unwrap()
        .1
        .clone();
    (path, r.out.clone())
}

#[divan::bench(args = ["BINARY32", "FLOAT32", "ASCII"], sample_count = 3, sample_size = 1)]
fn replay_one_hour_4khz_six_channels(bencher: Bencher, format: &str) {
    let (path, out) = record(format);
    bencher.bench(|| {
        let res = replay_and_write(&path, None, None, &out, &[]).unwrap();
        assert_eq!(res.samples, 14_400_001);
        assert!(res.relay.ost_count > 3000, "a pole slip every second");
        res.relay.events.len()
    });
}
