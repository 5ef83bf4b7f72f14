//! Frames slowed on purpose (`TESSERA_SLOW_FRAMES`), as a slow adapter's would be: each frame
//! is presented no sooner than a fixed time, plus a time for each triangle it drew, after it
//! was submitted. The event loop runs meanwhile, as it does while a real frame renders, so the
//! window tests can hold the governor and the input to a frame rate no machine of theirs has.

use std::time::Duration;

use anyhow::{Result, anyhow, bail};

pub const SLOW_VAR: &str = "TESSERA_SLOW_FRAMES";

/// How long a frame takes at least: `fixed`, and `per_triangle` for each triangle drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SlowFrames {
    pub fixed: Duration,
    pub per_triangle: Duration,
}

impl SlowFrames {
    /// The least time of a frame that drew `triangles`.
    pub fn least(&self, triangles: u64) -> Duration {
        self.fixed + self.per_triangle.saturating_mul(u32::try_from(triangles).unwrap_or(u32::MAX))
    }
}

/// `1000ms`, `2us/triangle`, or both, separated by a comma; empty or unset: not slowed.
pub fn parse(text: &str) -> Result<SlowFrames> {
    let mut slow = SlowFrames::default();
    for term in text.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let bad = || anyhow!("{SLOW_VAR}: {term:?} is not MSms or USus/triangle");
        let number = |digits: &str| digits.parse::<u64>().map_err(|_| bad());
        if let Some(us) = term.strip_suffix("us/triangle") {
            slow.per_triangle = Duration::from_micros(number(us)?);
        } else if let Some(ms) = term.strip_suffix("ms") {
            slow.fixed = Duration::from_millis(number(ms)?);
        } else {
            return Err(bad());
        }
    }
    Ok(slow)
}

/// What `SLOW_VAR` asks for; not slowed when it is not set.
pub fn from_env() -> Result<SlowFrames> {
    match std::env::var(SLOW_VAR) {
        Ok(text) => parse(&text),
        Err(std::env::VarError::NotPresent) => Ok(SlowFrames::default()),
        Err(e) => bail!("{SLOW_VAR}: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slow_frames_are_read_and_bad_ones_refused() {
        let both = parse("1000ms, 2us/triangle").unwrap();
        assert_eq!(both, SlowFrames { fixed: Duration::from_secs(1), per_triangle: Duration::from_micros(2) });
        assert_eq!(both.least(500_000), Duration::from_secs(2));
        assert_eq!(parse("").unwrap(), SlowFrames::default());
        for bad in ["1s", "ms", "-5ms", "2us", "3us/pixel"] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.contains(SLOW_VAR) && e.contains(bad), "{e}");
        }
    }
}
