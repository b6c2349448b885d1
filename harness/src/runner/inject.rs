//! Faults injected into every case of a run from the command line
//! (`vkgate run --inject KIND`, `vkgate render --inject KIND`), chosen at run
//! time in the real renderer, never by editing code. Each kind states what
//! it changes and what must not change.

use std::fmt;
use std::str::FromStr;
use vkgate_renderer::RenderConfig;

/// One injected fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Injection {
    /// `slow-gpu=P%`: a fraction P of the draws is drawn a second time with
    /// depth compare LESS_OR_EQUAL. The picture stays the same bit for bit;
    /// the GPU does more work, which a driver cannot skip (the colour write
    /// mask is full). Calibrates the timing gate: B runs with it, A without.
    SlowGpu { fraction: f32 },
    /// `drop-secondary`: with more than one recording thread, the last
    /// thread's secondary command buffer is not executed, so its range of
    /// draws is missing. One thread draws correctly: only the comparison
    /// across thread counts (equivalence) or the reference can see it.
    DropSecondary,
}

/// An `--inject` argument that does not parse.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--inject {given}: {why}")]
pub struct InjectionError {
    pub given: String,
    pub why: String,
}

impl FromStr for Injection {
    type Err = InjectionError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |why: &str| InjectionError {
            given: s.to_string(),
            why: why.to_string(),
        };
        let (kind, value) = s.split_once('=').unwrap_or((s, ""));
        match kind {
            "slow-gpu" => {
                let fraction = match value.strip_suffix('%') {
                    Some(p) => p.trim().parse::<f32>().map(|p| p / 100.0),
                    None => value.trim().parse::<f32>(),
                }
                .map_err(|_| err("expected slow-gpu=P% with P in (0, 100], e.g. slow-gpu=25%"))?;
                if !(fraction > 0.0 && fraction <= 1.0) {
                    return Err(err("the fraction must lie in (0, 100] %"));
                }
                Ok(Injection::SlowGpu { fraction })
            }
            "drop-secondary" if value.is_empty() => Ok(Injection::DropSecondary),
            "drop-secondary" => Err(err("drop-secondary takes no value")),
            _ => Err(err("unknown kind; known: slow-gpu=P%, drop-secondary")),
        }
    }
}

impl fmt::Display for Injection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Injection::SlowGpu { fraction } => write!(f, "slow-gpu={}%", fraction * 100.0),
            Injection::DropSecondary => f.write_str("drop-secondary"),
        }
    }
}

impl Injection {
    /// Applies the fault to a case's configuration.
    pub fn apply(&self, cfg: &mut RenderConfig) {
        match *self {
            Injection::SlowGpu { fraction } => cfg.slow_gpu = Some(fraction),
            Injection::DropSecondary => cfg.drop_last_secondary = true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_round_trips() {
        for (given, fraction) in [
            ("slow-gpu=25%", 0.25),
            ("slow-gpu=0.1", 0.1),
            ("slow-gpu=100%", 1.0),
        ] {
            let i: Injection = given.parse().unwrap();
            assert_eq!(i, Injection::SlowGpu { fraction });
            assert_eq!(i.to_string().parse::<Injection>().unwrap(), i);
        }
    }

    #[test]
    fn bad_input_names_the_argument() {
        assert_eq!(
            "drop-secondary".parse::<Injection>().unwrap().to_string(),
            "drop-secondary"
        );
        for given in [
            "drop-secondary=1",
            "slow-gpu",
            "slow-gpu=0%",
            "slow-gpu=150%",
            "slow-gpu=x",
            "fast-gpu=1%",
            "",
            "slow-gpu=NaN%",
        ] {
            let e = given.parse::<Injection>().unwrap_err();
            assert!(
                e.to_string().starts_with(&format!("--inject {given}: ")),
                "{e}"
            );
        }
    }
}
