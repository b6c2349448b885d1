//! `vkgate calibrate`: how each comparison method separates legal
//! differences from real faults, on the device at hand.
//!
//! For every canonical case (one thread, `tiled` or `two-pass`) of the
//! selection, it renders the case as the run does, then under held-out
//! legal variations (inside the envelope's range, off its grid), then under
//! every picture fault of the catalogue (`runner::inject`), and scores each
//! picture with every method against the reference (and the envelope). A
//! fault whose picture equals the plain one bit for bit is "invisible in
//! this fixture". One record per case × variation × method goes to
//! `calibration.json`; `analysis` sums them up (margins, ROC curves,
//! separability, per-fixture tolerance proposals) for `calibration.md` and
//! the report's calibration section.

pub mod analysis;

use crate::gate::compare::envelope::{self, Envelope, EnvelopeParams};
use crate::gate::compare::{self, FlipParams, Method, SsimParams, ThresholdParams};
use crate::gate::envelope_build::{apply, Variation};
use crate::gate::runner::inject::Injection;
use crate::gate::runner::render_config::{injected_fault, render_config, SceneCache, SceneSpec};
use crate::gate::suite::{Case, Suite};
use serde::{Deserialize, Serialize};
use std::path::Path;
use vkgate_renderer::Renderer;

/// The faults calibrated (each visible in some fixture of the default suite).
pub const FAULTS: [&str; 17] = [
    "viewport-shift=1px",
    "viewport-shift=0.5px",
    "lod-bias=2",
    "nearest",
    "v-flip",
    "drop-draw",
    "clear-off=8",
    "block",
    "swap-rb",
    "drop-secondary",
    "resolve-one-sample",
    "depth-off",
    "depth-reversed",
    "cull-wrong-face",
    "srgb-skip",
    "srgb-double",
    "material-swap",
];

/// Legal variations held out of the envelope's sweep (off its 1/16 grid,
/// inside its range).
pub const HELD_OUT: [Variation; 4] = [
    Variation {
        jitter: [1.5 / 16.0, -0.5 / 16.0],
        texel: [0.0, 0.0],
        lod_milli: 0,
    },
    Variation {
        jitter: [0.0, 0.0],
        texel: [0.5 / 16.0, 1.5 / 16.0],
        lod_milli: 0,
    },
    Variation {
        jitter: [0.0, 0.0],
        texel: [0.0, 0.0],
        lod_milli: 350,
    },
    Variation {
        jitter: [-0.7 / 16.0, 1.2 / 16.0],
        texel: [-1.3 / 16.0, 0.3 / 16.0],
        lod_milli: -150,
    },
];

/// One picture scored by one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    pub case: String,
    pub fixture: String,
    /// `legal` or `fault`.
    pub kind: String,
    /// The fault (a `--inject` kind) or the legal variation.
    pub variation: String,
    pub method: String,
    pub detected: bool,
    /// The method's measure (larger is more different; see `score_of`).
    pub score: f64,
    /// The score at the method's tolerance (`score > limit` fails, for the
    /// main measure; see `methods`).
    pub limit: f64,
    /// How far the score lies on its side of the limit, as a ratio: a legal
    /// picture's limit / score, a fault's score / limit (2 or more is the
    /// goal on both sides). None where it is unbounded (a legal score of 0,
    /// a limit of 0) or the fault is invisible.
    pub margin: Option<f64>,
    /// The fault changed no pixel of this fixture's picture.
    pub invisible: bool,
}

/// The methods scored, with the tolerances they are judged at and the
/// limit of their main measure: the suite's envelope (its score is
/// normalised, 1 is the limit), and the fixed tolerances of the others.
fn methods(env: &EnvelopeParams) -> Vec<(&'static str, Method, f64)> {
    vec![
        ("envelope", Method::Envelope(env.clone()), 1.0),
        (
            "threshold",
            Method::Threshold(ThresholdParams {
                channel: 3,
                max_failing_pixels: 16,
                allow_shift: true,
                max_shifted_fraction: 0.02,
            }),
            16.0,
        ),
        ("exact", Method::Exact, 0.0),
        ("ssim", Method::Ssim(SsimParams { min_score: 0.99 }), 0.01),
        (
            "flip",
            Method::Flip(FlipParams {
                max_mean: 0.01,
                max_at_percentile: 0.2,
                percentile: 0.99,
            }),
            0.01,
        ),
    ]
}

/// How far a score lies on its side of the limit (see [`Record::margin`]).
pub fn margin(kind: &str, score: f64, limit: f64, invisible: bool) -> Option<f64> {
    let m = if invisible || limit <= 0.0 {
        return None;
    } else if kind == "legal" {
        limit / score
    } else {
        score / limit
    };
    m.is_finite().then_some(m)
}

/// A method's measure of a comparison: for the envelope, the largest of its
/// counts over their limits (1 is the limit; the checks of derived levels
/// do not enter: calibrate scores only levels with a picture); for the
/// others their main metric.
fn score_of(method: &str, env: &EnvelopeParams, cmp: &compare::Comparison, pixels: f64) -> f64 {
    let m = |k: &str| cmp.metrics.get(k).copied().unwrap_or(0.0);
    match method {
        "envelope" => {
            let shifted_limit = (env.max_shifted_fraction * pixels).floor().max(1.0);
            (m("envelope_failing_pixels") / (env.max_failing_pixels as f64).max(1.0))
                .max(m("envelope_shifted_pixels") / shifted_limit)
                .max(m("envelope_max_excess") / f64::from(env.max_excess).max(1.0))
        }
        "threshold" => m("failing_pixels"),
        "exact" => m("differing_pixels"),
        "ssim" => 1.0 - m("ssim"),
        _ => m("flip_mean"),
    }
}

/// Calibrates every canonical case of `cases`.
///
/// A case the device's expectations list as failing (`fails.csv`) is a
/// known defect of the device, not a legal picture: its plain render is
/// recorded as `known-fail` (and must still fail), and no held-out
/// variation is added to it.
pub fn calibrate(
    renderer: &mut Renderer,
    suite: &Suite,
    cases: &[&Case],
    references: &Path,
    expectations: &crate::gate::expectations::Expectations,
    inputs: &crate::gate::inputs::Inputs,
) -> Result<Vec<Record>, crate::measure::error::MeasureError> {
    let mut out = vec![];
    let mut scenes = SceneCache::new(inputs);
    let renderer_driver = renderer.info().driver.clone();
    for case in cases {
        let Method::Envelope(env_params) = &*case.compare else {
            return Err(format!("{}: calibrate needs the envelope method", case.name).into());
        };
        if !case.is_canonical()
            || case.fixture.source.fault().is_some()
            || injected_fault(case).is_some()
            || renderer.info().samples_unsupported(case.msaa).is_some()
        {
            continue;
        }
        let rel = crate::gate::references::reference_path(suite, case);
        let ref_path = references.join(&rel);
        let Ok(reference) = compare::load_png(&ref_path) else {
            continue; // derived levels have no picture to score the others by
        };
        let env = Envelope::load(&ref_path, &reference, case.width, case.height)
            .map_err(|e| e.to_string())?;
        let (id, bounds) = scenes.upload(renderer, &SceneSpec::of(case))?;
        let base = render_config(case, &bounds, 1, case.timeout);
        let mut render = |cfg: &vkgate_renderer::RenderConfig| {
            renderer
                .render(id, cfg)
                .map(|f| f.picture().clone())
                .map_err(|e| format!("{}: {e}", case.name))
        };
        let plain = render(&base)?;
        let known_fail = expectations.expected_failure(&case.name).is_some();
        let plain_kind = if known_fail { "known-fail" } else { "legal" };
        let mut pictures = vec![(plain_kind, "as the run draws it".to_string(), plain.clone())];
        // Held-out variations are legal on the device that blessed the
        // references only: on another device they add to its own legal
        // differences (measured on an H100: up to 1.9x the limit), which no
        // implementation would combine.
        if !known_fail
            && compare::provenance(&ref_path).is_some_and(|p| p.driver == renderer_driver)
        {
            for v in HELD_OUT {
                pictures.push(("legal", format!("{v:?}"), render(&apply(&base, v))?));
            }
        }
        for fault in FAULTS {
            let inj: Injection = fault
                .parse()
                .map_err(|e: crate::gate::runner::inject::InjectionError| e.to_string())?;
            let mut cfg = base.clone();
            inj.apply(&mut cfg);
            if fault == "drop-secondary" {
                cfg.threads = 2; // one thread has nothing to drop
            }
            let mut p = render(&cfg)?;
            inj.after_readback(&mut p);
            pictures.push(("fault", fault.to_string(), p));
        }
        let pixels = f64::from(case.width * case.height);
        for (kind, variation, picture) in &pictures {
            let invisible = *kind == "fault" && *picture == plain;
            for (name, method, limit) in methods(env_params) {
                let cmp = match &method {
                    Method::Envelope(p) => envelope::compare(p, picture, &env, case.msaa),
                    m => compare::compare(m, picture, &reference),
                };
                let score = score_of(name, env_params, &cmp, pixels);
                out.push(Record {
                    case: case.name.clone(),
                    fixture: case.fixture.name.clone(),
                    kind: kind.to_string(),
                    variation: variation.clone(),
                    method: name.to_string(),
                    detected: !cmp.passed,
                    score,
                    limit,
                    margin: margin(kind, score, limit, invisible),
                    invisible,
                });
            }
        }
    }
    let errors = renderer.take_validation_errors();
    if !errors.is_empty() {
        return Err(format!("validation: {}", errors.join(" | ")).into());
    }
    Ok(out)
}
