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
//! `calibration.json`; `calibration.md` sums them up per method.

use crate::compare::envelope::{self, Envelope, EnvelopeParams};
use crate::compare::{self, FlipParams, Method, SsimParams, ThresholdParams};
use crate::envelope_build::{apply, Variation};
use crate::runner::inject::Injection;
use crate::runner::render_config::{injected_fault, render_config, SceneCache, SceneSpec};
use crate::suite::{Case, Suite};
use serde::Serialize;
use std::fmt::Write as _;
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
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Record {
    pub case: String,
    pub fixture: String,
    /// `legal` or `fault`.
    pub kind: &'static str,
    /// The fault or the variation.
    pub variation: String,
    pub method: &'static str,
    pub detected: bool,
    /// The method's measure (larger is more different; see `score_of`).
    pub score: f64,
    /// The fault changed no pixel of this fixture's picture.
    pub invisible: bool,
}

/// The methods scored, with the tolerances they are judged at: the suite's
/// envelope, and the fixed tolerances of the others.
fn methods(env: &EnvelopeParams) -> Vec<(&'static str, Method)> {
    vec![
        ("envelope", Method::Envelope(env.clone())),
        (
            "threshold",
            Method::Threshold(ThresholdParams {
                channel: 3,
                max_failing_pixels: 16,
                allow_shift: true,
                max_shifted_fraction: 0.02,
            }),
        ),
        ("exact", Method::Exact),
        ("ssim", Method::Ssim(SsimParams { min_score: 0.99 })),
        (
            "flip",
            Method::Flip(FlipParams {
                max_mean: 0.01,
                max_at_percentile: 0.2,
                percentile: 0.99,
            }),
        ),
    ]
}

/// A method's measure of a comparison: for the envelope, the largest of its
/// counts over their limits (1 is the limit); for the others their main
/// metric.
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
pub fn calibrate(
    renderer: &mut Renderer,
    suite: &Suite,
    cases: &[&Case],
    references: &Path,
) -> Result<Vec<Record>, String> {
    let mut out = vec![];
    let mut scenes = SceneCache::default();
    let renderer_driver = renderer.info().driver.clone();
    for case in cases {
        let Method::Envelope(env_params) = &*case.compare else {
            return Err(format!(
                "{}: calibrate needs the envelope method",
                case.name
            ));
        };
        if !case.is_canonical()
            || case.fixture.source.fault().is_some()
            || injected_fault(case).is_some()
            || renderer.info().samples_unsupported(case.msaa).is_some()
        {
            continue;
        }
        let rel = crate::runner::execute::reference_path(suite, case);
        let ref_path = references.join(&rel);
        let Ok(reference) = compare::load_png(&ref_path) else {
            continue; // derived levels have no picture to score the others by
        };
        let env = Envelope::load(
            &ref_path,
            &crate::compare::digest(&reference),
            case.width,
            case.height,
        )
        .map_err(|e| e.to_string())?;
        let (id, bounds) = scenes.upload(renderer, &SceneSpec::of(&case.fixture.source))?;
        let base = render_config(case, &bounds, 1, case.timeout);
        let mut render = |cfg: &vkgate_renderer::RenderConfig| {
            renderer
                .render(id, cfg)
                .map(|f| f.picture().clone())
                .map_err(|e| format!("{}: {e}", case.name))
        };
        let plain = render(&base)?;
        let mut pictures = vec![("legal", "as the run draws it".to_string(), plain.clone())];
        // Held-out variations are legal on the device that blessed the
        // references only: on another device they add to its own legal
        // differences (measured on an H100: up to 1.9x the limit), which no
        // implementation would combine.
        if compare::blessed_on(&ref_path).is_some_and(|(d, _)| d == renderer_driver) {
            for v in HELD_OUT {
                pictures.push(("legal", format!("{v:?}"), render(&apply(&base, v))?));
            }
        }
        for fault in FAULTS {
            let inj: Injection = fault
                .parse()
                .map_err(|e: crate::runner::inject::InjectionError| e.to_string())?;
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
            for (name, method) in methods(env_params) {
                let cmp = match &method {
                    Method::Envelope(p) => envelope::compare(p, picture, &env, case.msaa),
                    m => compare::compare(m, picture, &reference),
                };
                out.push(Record {
                    case: case.name.clone(),
                    fixture: case.fixture.name.clone(),
                    kind,
                    variation: variation.clone(),
                    method: name,
                    detected: !cmp.passed,
                    score: score_of(name, env_params, &cmp, pixels),
                    invisible,
                });
            }
        }
    }
    let errors = renderer.take_validation_errors();
    if !errors.is_empty() {
        return Err(format!("validation: {}", errors.join(" | ")));
    }
    Ok(out)
}

/// Per method: false alarms on legal pictures, visible faults caught, the
/// worst legal and the weakest caught score.
pub fn summary(records: &[Record], device: &str) -> String {
    let mut out = format!("# Calibration on {device}\n\n");
    let _ = writeln!(
        out,
        "| method | legal pictures | false alarms | worst legal score | visible faults | caught | weakest fault score | invisible |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|");
    let mut names: Vec<&str> = records.iter().map(|r| r.method).collect();
    names.dedup();
    names.sort_unstable();
    names.dedup();
    for m in names {
        let of = |k: &'static str| records.iter().filter(move |r| r.method == m && r.kind == k);
        let legal: Vec<_> = of("legal").collect();
        let visible: Vec<_> = of("fault").filter(|r| !r.invisible).collect();
        let worst = legal.iter().map(|r| r.score).fold(0.0, f64::max);
        let weakest = visible
            .iter()
            .map(|r| r.score)
            .fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            out,
            "| {m} | {} | {} | {worst:.3} | {} | {} | {weakest:.3} | {} |",
            legal.len(),
            legal.iter().filter(|r| r.detected).count(),
            visible.len(),
            visible.iter().filter(|r| r.detected).count(),
            of("fault").filter(|r| r.invisible).count(),
        );
    }
    let _ = writeln!(
        out,
        "\nScores: envelope = the largest of its counts over their limits (above 1 fails); threshold = failing pixels (limit 16); exact = differing pixels; ssim = 1 - SSIM (limit 0.01); flip = mean FLIP (limit 0.01)."
    );
    let mut invisible: Vec<String> = records
        .iter()
        .filter(|r| r.invisible && r.method == "envelope")
        .map(|r| format!("{} in {}", r.variation, r.case))
        .collect();
    invisible.sort();
    invisible.dedup();
    if !invisible.is_empty() {
        let _ = writeln!(
            out,
            "\nInvisible in this fixture: {}.",
            invisible.join("; ")
        );
    }
    out
}

/// Whether the default method (envelope) failed a legal picture or missed
/// a visible fault: what makes `calibrate` exit 1.
pub fn defects(records: &[Record]) -> Vec<String> {
    records
        .iter()
        .filter(|r| r.method == "envelope")
        .filter(|r| {
            (r.kind == "legal" && r.detected) || (r.kind == "fault" && !r.invisible && !r.detected)
        })
        .map(|r| {
            format!(
                "{}: {} {} (score {:.3})",
                r.case,
                if r.kind == "legal" {
                    "legal variation failed:"
                } else {
                    "fault undetected:"
                },
                r.variation,
                r.score
            )
        })
        .collect()
}
