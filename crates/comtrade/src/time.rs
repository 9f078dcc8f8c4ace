//! The `.cfg` date/time stamps of the first sample and of the trigger.
//!
//! Revisions 1999 and 2013 write `dd/mm/yyyy,hh:mm:ss.ssssss`; revision 1991 writes
//! `mm/dd/yy,hh:mm:ss.ssssss`. Revision 2013 may give nine fractional digits (nanosecond
//! resolution), which also makes the data file's time stamps count nanoseconds.

use super::error::{quote, ComtradeError, Location, Result};
use super::Revision;

/// A calendar date and time of day, to the nanosecond.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Timestamp {
    /// As written: a 1991 file's two-digit year stays two-digit (no century is guessed).
    pub year: u16,
    /// 1–12 (0 if the file left it unknown).
    pub month: u8,
    /// 1–31 (0 if the file left it unknown).
    pub day: u8,
    pub hour: u8,
    pub minute: u8,
    /// 0–60 (60: a leap second).
    pub second: u8,
    /// Fraction of the second in nanoseconds, 0–999 999 999.
    pub nanos: u32,
    /// Written with nine fractional digits (nanoseconds) rather than six (microseconds).
    pub nanosecond_resolution: bool,
}

/// Days from 1970-01-01 to the given proleptic Gregorian date (H. Hinnant's algorithm).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The date `days` after 1970-01-01.
fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

const NS_PER_S: i128 = 1_000_000_000;
const NS_PER_DAY: i128 = 86_400 * NS_PER_S;

impl Timestamp {
    /// Nanoseconds since 1970-01-01 00:00 (unknown day or month count as 1).
    fn total_nanos(&self) -> i128 {
        let days = days_from_civil(
            i64::from(self.year),
            i64::from(self.month.max(1)),
            i64::from(self.day.max(1)),
        );
        let secs =
            i128::from(self.hour) * 3600 + i128::from(self.minute) * 60 + i128::from(self.second);
        i128::from(days) * NS_PER_DAY + secs * NS_PER_S + i128::from(self.nanos)
    }

    fn from_total_nanos(total: i128, nanosecond_resolution: bool) -> Timestamp {
        let days = total.div_euclid(NS_PER_DAY);
        let rem = total.rem_euclid(NS_PER_DAY);
        let (y, m, d) = civil_from_days(days.clamp(-1_000_000, 1_000_000) as i64);
        let secs = rem / NS_PER_S;
        Timestamp {
            year: y.clamp(0, 9999) as u16,
            month: m as u8,
            day: d as u8,
            hour: (secs / 3600) as u8,
            minute: (secs / 60 % 60) as u8,
            second: (secs % 60) as u8,
            nanos: (rem % NS_PER_S) as u32,
            nanosecond_resolution,
        }
    }

    /// Seconds from `earlier` to `self` (negative if `self` is earlier).
    pub fn seconds_since(&self, earlier: &Timestamp) -> f64 {
        let d = self.total_nanos() - earlier.total_nanos();
        (d / NS_PER_S) as f64 + (d % NS_PER_S) as f64 * 1e-9
    }

    /// This time plus `seconds`, rounded to the resolution it is written with (µs or ns).
    /// Non-finite offsets leave it unchanged.
    pub fn plus_seconds(&self, seconds: f64) -> Timestamp {
        if !seconds.is_finite() {
            return *self;
        }
        let unit: i128 = if self.nanosecond_resolution { 1 } else { 1000 };
        let whole = seconds.floor();
        let frac_ns = ((seconds - whole) * 1e9).round() as i128;
        let whole = whole.clamp(-1e15, 1e15) as i128;
        let mut t = self.total_nanos() + whole * NS_PER_S + frac_ns;
        t = (t + unit / 2).div_euclid(unit) * unit;
        Timestamp::from_total_nanos(t, self.nanosecond_resolution)
    }

    /// The `.cfg` text: `dd/mm/yyyy,hh:mm:ss.ssssss` (`mm/dd/yy,…` for 1991; nine fractional
    /// digits when [`nanosecond_resolution`](Self::nanosecond_resolution)).
    pub fn to_cfg(&self, rev: Revision) -> String {
        let frac = if self.nanosecond_resolution {
            format!("{:09}", self.nanos.min(999_999_999))
        } else {
            format!("{:06}", self.nanos.min(999_999_999) / 1000)
        };
        let time = format!(
            "{:02}:{:02}:{:02}.{frac}",
            self.hour, self.minute, self.second
        );
        match rev {
            Revision::R1991 => format!(
                "{:02}/{:02}/{:02},{time}",
                self.month,
                self.day,
                self.year % 100
            ),
            _ => format!("{:02}/{:02}/{:04},{time}", self.day, self.month, self.year),
        }
    }

    /// Parse the `.cfg` text of one time stamp (line `line` of `file`, field `field`).
    pub(crate) fn parse(
        text: &str,
        rev: Revision,
        file: &str,
        line: usize,
        field: &str,
    ) -> Result<Timestamp> {
        let err = |m: String| ComtradeError::new(file, Location::Line(line), field, m);
        let (date, time) = text
            .split_once(',')
            .ok_or_else(|| err(format!("expected `date,time`, found {}", quote(text))))?;
        let (date, time) = (date.trim(), time.trim());
        let d: Vec<&str> = date.split('/').collect();
        let [p1, p2, p3] = d.as_slice() else {
            return Err(err(format!(
                "expected a date like dd/mm/yyyy, found {}",
                quote(date)
            )));
        };
        let num = |s: &str, what: &str, max_digits: usize, max: u32| -> Result<u32> {
            let s = s.trim();
            if s.is_empty() || s.len() > max_digits || !s.bytes().all(|b| b.is_ascii_digit()) {
                return Err(err(format!("{what} must be a number, found {}", quote(s))));
            }
            let v: u32 = s
                .parse()
                .map_err(|_| err(format!("{what} must be a number, found {}", quote(s))))?;
            if v > max {
                return Err(err(format!("{what} {v} is out of range 0–{max}")));
            }
            Ok(v)
        };
        let (day_s, month_s) = match rev {
            Revision::R1991 => (p2, p1),
            _ => (p1, p2),
        };
        let day = num(day_s, "day", 2, 31)?;
        let month = num(month_s, "month", 2, 12)?;
        let year = num(p3, "year", 4, 9999)?;
        let t: Vec<&str> = time.split(':').collect();
        let [h, mi, s] = t.as_slice() else {
            return Err(err(format!(
                "expected a time like hh:mm:ss.ssssss, found {}",
                quote(time)
            )));
        };
        let hour = num(h, "hour", 2, 23)?;
        let minute = num(mi, "minute", 2, 59)?;
        let (sec_s, frac_s) = match s.split_once('.') {
            Some((a, b)) => (a, b.trim()),
            None => (*s, ""),
        };
        let second = num(sec_s, "second", 2, 60)?;
        if frac_s.len() > 9 || !frac_s.bytes().all(|b| b.is_ascii_digit()) {
            return Err(err(format!(
                "fraction of a second must be up to 9 digits, found {}",
                quote(frac_s)
            )));
        }
        let mut nanos: u32 = 0;
        for b in frac_s.bytes().chain(std::iter::repeat(b'0')).take(9) {
            nanos = nanos * 10 + u32::from(b - b'0');
        }
        Ok(Timestamp {
            year: year as u16,
            month: month as u8,
            day: day as u8,
            hour: hour as u8,
            minute: minute as u8,
            second: second as u8,
            nanos,
            nanosecond_resolution: frac_s.len() > 6,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ts(text: &str, rev: Revision) -> Timestamp {
        Timestamp::parse(text, rev, "t.cfg", 1, "start").unwrap()
    }

    #[test]
    fn parses_both_date_orders_and_resolutions() {
        let a = ts("13/07/2024,10:20:30.123456", Revision::R2013);
        assert_eq!((a.day, a.month, a.year), (13, 7, 2024));
        assert_eq!(
            (a.hour, a.minute, a.second, a.nanos),
            (10, 20, 30, 123_456_000)
        );
        assert!(!a.nanosecond_resolution);
        let b = ts("07/13/24,10:20:30.123456789", Revision::R1991);
        assert_eq!((b.day, b.month, b.year), (13, 7, 24));
        assert_eq!(b.nanos, 123_456_789);
        assert!(b.nanosecond_resolution);
        assert_eq!(ts("1/2/2000,0:0:5", Revision::R1999).nanos, 0);
    }

    #[test]
    fn writes_what_it_reads() {
        for (text, rev) in [
            ("13/07/2024,10:20:30.123456", Revision::R2013),
            ("13/07/2024,10:20:30.000000001", Revision::R2013),
            ("07/13/24,23:59:59.999999", Revision::R1991),
        ] {
            assert_eq!(ts(text, rev).to_cfg(rev), text);
        }
    }

    #[test]
    fn differences_cross_days_months_and_leap_years() {
        let a = ts("28/02/2024,23:59:59.500000", Revision::R2013);
        let b = ts("01/03/2024,00:00:00.250000", Revision::R2013);
        // 2024 is a leap year: 29 Feb lies between.
        assert!((b.seconds_since(&a) - (86_400.0 + 0.75)).abs() < 1e-9);
        assert!((a.seconds_since(&b) + (86_400.0 + 0.75)).abs() < 1e-9);
        let c = a.plus_seconds(86_400.75);
        assert_eq!(c, b);
        // Microsecond resolution rounds; nanosecond keeps.
        let d = ts("31/12/1999,23:59:59.999999", Revision::R1999).plus_seconds(0.0000006);
        assert_eq!(d.to_cfg(Revision::R1999), "01/01/2000,00:00:00.000000");
        let e = ts("01/01/2000,00:00:00.000000000", Revision::R2013).plus_seconds(1.5e-9);
        assert_eq!(e.nanos, 2);
    }

    #[test]
    fn rejects_malformed_text_naming_the_field() {
        for bad in [
            "",
            "13/07/2024",
            "13-07-2024,10:00:00",
            "32/01/2024,10:00:00",
            "13/13/2024,10:00:00",
            "13/07/2024,24:00:00",
            "13/07/2024,10:00",
            "13/07/2024,10:00:00.1234567890",
            "13/07/2024,10:00:0x",
            "13/07/99999,10:00:00",
            "١٣/07/2024,10:00:00",
        ] {
            let e = Timestamp::parse(bad, Revision::R2013, "t.cfg", 9, "trigger").unwrap_err();
            assert_eq!(e.location, Location::Line(9), "{bad}");
            assert_eq!(e.field, "trigger");
        }
    }
}
