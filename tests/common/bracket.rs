//! Frame tests bracketed: a comparison that asserts a match names a [`Bracket`], the bar a
//! correct picture must stay within and the bar a deliberately broken picture must reach, so
//! each threshold sits between two measured values. `docs/thresholds.md` lists every bracket
//! with the values last measured; `tests/thresholds.rs` holds that table to the brackets and
//! every matching frame test to a bracket of its own.

use std::io::Write;
use std::path::PathBuf;

/// One threshold and its negative control. Larger values are further from a match. The
/// fields are literals, so that `tests/thresholds.rs` can read them from the source.
pub struct Bracket {
    /// The row's name in `docs/thresholds.md`.
    pub name: &'static str,
    /// What is measured, over which pixels.
    pub metric: &'static str,
    /// A correct picture measures at most this.
    pub pass: f64,
    /// The broken picture measures at least this (above `pass`: the margin the bar keeps).
    pub fail: f64,
    /// What the broken picture breaks.
    pub breakage: &'static str,
}

/// Set to 1 to record values without judging them: how the bars of a new bracket are measured.
pub const MEASURE_ENV: &str = "TESSERA_MEASURE_BRACKETS";

fn measuring() -> bool {
    let on = std::env::var(MEASURE_ENV).is_ok_and(|v| v == "1");
    assert!(!on || std::env::var_os("CI").is_none(), "{MEASURE_ENV}=1 is refused under CI: nothing would be judged");
    on
}

/// Where each check appends its measured value: one line a check, read by
/// `TESSERA_UPDATE_THRESHOLDS=1 cargo test --test thresholds` into the table.
pub fn record_path() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("brackets.tsv")
}

impl Bracket {
    /// A correct picture: `value` must be at most the pass bar.
    pub fn good(&self, what: &str, value: f64) {
        self.record("good", what, value);
        assert!(
            measuring() || value <= self.pass,
            "{} ({what}): {} {value} is above the pass bar {}",
            self.name,
            self.metric,
            self.pass
        );
    }

    /// The broken picture: `value` must reach the fail bar, or the check could not fail.
    pub fn broken(&self, what: &str, value: f64) {
        self.record("broken", what, value);
        assert!(
            measuring() || value >= self.fail,
            "{} ({what}, {}): {} {value} is below the fail bar {}: the check cannot tell it apart",
            self.name,
            self.breakage,
            self.metric,
            self.fail
        );
    }

    fn record(&self, kind: &str, what: &str, value: f64) {
        eprintln!("{}: {kind} {what}: {value:.5} (pass ≤ {}, fail ≥ {})", self.name, self.pass, self.fail);
        let line = format!("{}\t{kind}\t{value}\t{what}\n", self.name);
        // One write a line on a file opened to append: the tests of one binary run in
        // threads, and several binaries may run at once.
        let file = std::fs::OpenOptions::new().create(true).append(true).open(record_path());
        if let Ok(mut file) = file {
            let _ = file.write_all(line.as_bytes());
        }
    }
}
