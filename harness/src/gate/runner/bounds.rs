//! Timing bounds of a suite, evaluated after the run from the raw samples:
//! a bound fails only when it is exceeded beyond the measured noise and by
//! more than a minimum effect (see `stats`). Bounds whose conditions do not
//! hold here (too few cores, another device class) are not evaluated. On
//! shared machines they are reported; with `gate` they fail their case.

use crate::gate::judge::Findings;
use crate::gate::suite::{Bound, DeviceClass, Limit, Metric, Suite};
use crate::stats::{self, BoundVerdict, Measured};
use vkgate_schema::CaseResult;
use vkgate_schema::Outcome;

/// Minimum effect beyond a bound before it fails: 5 %.
pub const MIN_EFFECT: f64 = 0.05;

fn samples(r: &CaseResult, metric: Metric) -> Vec<f64> {
    let Some(t) = &r.timings else { return vec![] };
    let from_samples = t.samples.as_ref().map(|s| match metric {
        Metric::Record => s.record_ms.clone(),
        Metric::Gpu | Metric::GpuPass => s.gpu_ms.clone(),
        Metric::Frame => s.frame_ms.clone(),
        _ => vec![],
    });
    match from_samples {
        Some(v) if !v.is_empty() => v,
        _ => match metric {
            Metric::Record => vec![t.record_ms],
            Metric::RecordThread => vec![t
                .threads
                .iter()
                .map(|s| s.end_ms - s.start_ms)
                .fold(0.0, f64::max)],
            Metric::Submit => vec![t.submit_ms],
            Metric::Readback => vec![t.readback_ms],
            Metric::Gpu => t.gpu_ms.into_iter().collect(),
            Metric::GpuPass => t.gpu_segments.get("pass").copied().into_iter().collect(),
            Metric::Frame => vec![],
        },
    }
}

fn applies(b: &Bound, cores: u32, device_type: &str) -> Result<(), String> {
    if let Some(min) = b.min_cores {
        if cores < min {
            return Err(format!("needs at least {min} cores, this host has {cores}"));
        }
    }
    if !b.device_class.is_empty() {
        let class = match device_type {
            "discrete" => Some(DeviceClass::Discrete),
            "integrated" => Some(DeviceClass::Integrated),
            "virtual" => Some(DeviceClass::Virtual),
            "cpu" => Some(DeviceClass::Cpu),
            _ => None,
        };
        if !class.is_some_and(|c| b.device_class.contains(&c)) {
            return Err(format!(
                "applies to {} devices, this one is {device_type}",
                b.device_class
                    .iter()
                    .map(|c| c.name())
                    .collect::<Vec<_>>()
                    .join(" or ")
            ));
        }
    }
    Ok(())
}

/// Evaluates every bound on the finished cases, adding a note to each case a
/// bound names; with `gate`, an exceeded bound fails its case.
pub fn evaluate(
    suite: &Suite,
    bounds: &[Bound],
    cases: &[CaseResult],
    findings: &mut [Findings],
    cores: u32,
    device_type: &str,
    gate: bool,
) {
    for bound in bounds {
        let applicable = applies(bound, cores, device_type);
        for i in 0..cases.len() {
            let Some(case) = suite.case(&cases[i].name) else {
                continue;
            };
            if !bound.case.matches(case) || cases[i].outcome == Outcome::Skip {
                continue;
            }
            if let Err(why) = &applicable {
                findings[i]
                    .notes
                    .push(format!("timing bound not evaluated: {why}"));
                continue;
            }
            let a = samples(&cases[i], bound.metric);
            let label_a = format!("{:?}({})", bound.metric, cases[i].name).to_lowercase();
            let check = match &bound.limit {
                Limit::Absolute(limit) => stats::check_absolute_bound(
                    Measured::new(&label_a, &a),
                    limit.as_secs_f64() * 1e3,
                    MIN_EFFECT,
                    stats::DEFAULT_CONFIDENCE,
                ),
                Limit::Ratio { at_most, .. } => {
                    let Some(base_name) = bound.baseline_for(case) else {
                        continue;
                    };
                    let Some(base) = cases.iter().find(|c| c.name == base_name) else {
                        findings[i].notes.push(format!(
                            "timing bound not evaluated: its baseline {base_name} did not run"
                        ));
                        continue;
                    };
                    let b = samples(base, bound.metric);
                    let label_b = format!("{:?}({})", bound.metric, base_name).to_lowercase();
                    stats::check_relative_bound(
                        Measured::new(&label_a, &a),
                        Measured::new(&label_b, &b),
                        *at_most,
                        MIN_EFFECT,
                        stats::DEFAULT_CONFIDENCE,
                    )
                }
            };
            let f = &mut findings[i];
            let gated = gate && check.verdict == BoundVerdict::Exceeded;
            f.notes.push(format!(
                "timing bound {}: {}{}",
                check.verdict,
                check.message,
                if check.verdict == BoundVerdict::Exceeded && !gate {
                    " (reported, not gated)"
                } else {
                    ""
                }
            ));
            // A failure to judge with the case (`crate::gate::judge`).
            if gated {
                f.failures.push(format!("timing: {}", check.message));
            }
        }
    }
}

/// Notes on every case a bound names why it was not evaluated.
pub fn not_evaluated(
    suite: &Suite,
    bounds: &[Bound],
    cases: &[CaseResult],
    findings: &mut [Findings],
    why: &str,
) {
    for bound in bounds {
        for (r, f) in cases.iter().zip(findings.iter_mut()) {
            if suite.case(&r.name).is_some_and(|c| bound.case.matches(c)) {
                f.notes.push(format!("timing bound not evaluated: {why}"));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gate::suite::LoadOptions;
    use std::path::Path;
    use vkgate_schema::{CaseTimings, Samples};

    const SUITE: &str = r#"
[defaults]
threads = [1, 4]
compare = { method = "exact" }
[[fixture]]
name = "grid"
mesh = "grid.obj"
[[bound]]
metric = "record"
case = { threads = 4 }
at_most = 0.35
of = { threads = 1 }
min_cores = 4
"#;

    fn case(name: &str, record: &[f64]) -> CaseResult {
        let mut r = CaseResult::new(name, Outcome::Pass, vkgate_schema::Verdict::Pass);
        r.timings = Some(CaseTimings {
            samples: Some(Samples {
                record_ms: record.to_vec(),
                ..Samples::default()
            }),
            ..CaseTimings::default()
        });
        r
    }

    fn run(t4: &[f64], cores: u32, gate: bool) -> Vec<CaseResult> {
        let suite = Suite::parse(
            SUITE,
            Path::new("bounds.toml"),
            LoadOptions {
                check_meshes: false,
                ..LoadOptions::default()
            },
        )
        .unwrap();
        let names: Vec<String> = suite.cases().iter().map(|c| c.name.clone()).collect();
        let t1: Vec<f64> = (0..20).map(|i| 10.0 + (i % 5) as f64 * 0.1).collect();
        let cases = vec![case(&names[0], &t1), case(&names[1], t4)];
        let mut findings = vec![Findings::default(); cases.len()];
        evaluate(
            &suite,
            &suite.bounds,
            &cases,
            &mut findings,
            cores,
            "discrete",
            gate,
        );
        cases
            .iter()
            .zip(&findings)
            .map(|(c, f)| {
                let (attempts, expected) = crate::gate::judge::Attempts::recorded(c);
                crate::gate::judge::judge(&attempts, f, &expected)
            })
            .collect()
    }

    #[test]
    fn a_clear_excess_fails_only_when_gated() {
        let slow: Vec<f64> = (0..20).map(|i| 6.0 + (i % 5) as f64 * 0.05).collect(); // 0.6 > 0.35
        let reported = run(&slow, 16, false);
        assert_eq!(reported[1].outcome, Outcome::Pass);
        assert!(
            reported[1].notes[0].contains("reported, not gated"),
            "{:?}",
            reported[1].notes
        );
        let gated = run(&slow, 16, true);
        assert_eq!(gated[1].outcome, Outcome::Fail);
        assert_eq!(gated[1].attempts, vec![Outcome::Fail]);
        assert_eq!(gated[1].verdict, vkgate_schema::Verdict::Regression);
        assert!(
            gated[1].message.starts_with("timing: "),
            "{}",
            gated[1].message
        );
    }

    #[test]
    fn within_the_bound_passes_and_too_few_cores_is_not_evaluated() {
        let fast: Vec<f64> = (0..20).map(|i| 3.0 + (i % 5) as f64 * 0.05).collect(); // 0.3 <= 0.35
        let ok = run(&fast, 16, true);
        assert_eq!(ok[1].outcome, Outcome::Pass);
        assert!(
            ok[1].notes[0].starts_with("timing bound within"),
            "{:?}",
            ok[1].notes
        );
        let few = run(&fast, 2, true);
        assert!(
            few[1].notes[0].contains("needs at least 4 cores"),
            "{:?}",
            few[1].notes
        );
    }
}
