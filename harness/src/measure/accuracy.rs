//! `vkgate accuracy`: speed against accuracy. For each fixture, view and
//! resolution of a suite, one device-independent ground truth is rendered
//! (4x the resolution, the device's highest sample count, trilinear
//! filtering with no LOD bias, so that each sample is filtered over its own
//! footprint, box-downsampled 4x4 in linear light: supersampling, done
//! once); then every knob that
//! changes accuracy — MSAA × render scale × texture filtering, and detail
//! (the mesh simplified to a half, a quarter, or about one triangle per
//! covered sample) — is rendered,
//! timed (median GPU time of K frames) and scored by its mean FLIP error
//! against the ground truth. The results feed report.html's scatter and
//! Pareto front (metric `ground_truth_flip_mean`).

use crate::gate::compare::{self, FlipParams, Method};
use crate::gate::suite::{Case, FixtureSource, Suite};
use image::RgbaImage;
use std::collections::BTreeSet;
use vkgate_renderer::scene::detail::{self, Detail};
use vkgate_renderer::{Renderer, SampleCount, TextureFilter, TextureOverride};
use vkgate_schema::{CaseResult, CaseTimings, PointKey, Results, RunHeader, Samples};
use vkgate_schema::{Outcome, Verdict};

pub const SCALES: [f32; 3] = [0.5, 1.0, 2.0];
/// Detail levels beside full (scale 1, mipmapped): a half, a quarter, and
/// about one triangle per covered sample.
pub const DETAILS: [Detail; 3] = [Detail::Ratio(0.5), Detail::Ratio(0.25), Detail::Auto];
pub const FILTERS: [TextureFilter; 3] = [
    TextureFilter::Nearest,
    TextureFilter::Linear,
    TextureFilter::Mipmapped,
];

/// One measured point.
#[derive(Clone, Debug)]
pub struct Point {
    pub name: String,
    pub group: String,
    pub error: f64,
    pub gpu_ms: f64,
}

fn srgb_to_linear(v: u8) -> f32 {
    let s = v as f32 / 255.0;
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(l: f32) -> u8 {
    let s = if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (s.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Averages `f`×`f` blocks in linear light (alpha linearly).
pub fn box_downsample(img: &RgbaImage, f: u32) -> RgbaImage {
    let (w, h) = (img.width() / f, img.height() / f);
    let n = (f * f) as f32;
    RgbaImage::from_fn(w, h, |x, y| {
        let mut acc = [0f32; 4];
        for dy in 0..f {
            for dx in 0..f {
                let p = img.get_pixel(x * f + dx, y * f + dy).0;
                for c in 0..3 {
                    acc[c] += srgb_to_linear(p[c]);
                }
                acc[3] += p[3] as f32;
            }
        }
        image::Rgba([
            linear_to_srgb(acc[0] / n),
            linear_to_srgb(acc[1] / n),
            linear_to_srgb(acc[2] / n),
            (acc[3] / n).round() as u8,
        ])
    })
}

/// Brings a picture rendered at another scale to the output size: an exact
/// box filter for integer downscales, bilinear (in sRGB) for upscales.
fn to_size(img: &RgbaImage, w: u32, h: u32) -> RgbaImage {
    if img.width() == w && img.height() == h {
        img.clone()
    } else if img.width().is_multiple_of(w) && img.width() > w {
        box_downsample(img, img.width() / w)
    } else {
        image::imageops::resize(img, w, h, image::imageops::FilterType::Triangle)
    }
}

/// Points on the Pareto front: no other point is at least as good in both
/// error and time and better in one.
pub fn pareto(points: &[Point]) -> Vec<bool> {
    points
        .iter()
        .map(|p| {
            !points.iter().any(|q| {
                q.group == p.group
                    && q.error <= p.error
                    && q.gpu_ms <= p.gpu_ms
                    && (q.error < p.error || q.gpu_ms < p.gpu_ms)
            })
        })
        .collect()
}

/// Measures every (fixture, view, resolution) of `cases`.
pub fn measure(
    renderer: &mut Renderer,
    suite: &Suite,
    cases: &[&Case],
    repeat: u32,
    target_samples: Option<&[u32]>,
    inputs: &crate::gate::inputs::Inputs,
) -> Result<(Vec<CaseResult>, Vec<Point>), crate::measure::error::MeasureError> {
    let mut seen = BTreeSet::new();
    let mut results = vec![];
    let mut points = vec![];
    // Sample counts both the host and the target (`--profile`) offer.
    let usable = |s: u32| {
        renderer.info().supports_samples(s) && target_samples.is_none_or(|t| t.contains(&s))
    };
    let max_samples = [SampleCount::X8, SampleCount::X4, SampleCount::X2]
        .into_iter()
        .find(|s| usable(s.get()))
        .unwrap_or(SampleCount::X1);
    let msaa_levels: BTreeSet<SampleCount> = cases
        .iter()
        .filter(|c| usable(c.msaa))
        .map(|c| crate::gate::runner::render_config::sample_count(c))
        .collect();
    for case in cases {
        let FixtureSource::Mesh(mesh) = &case.fixture.source else {
            continue;
        };
        let group = format!(
            "{}/{}/{}x{}",
            case.fixture.name, case.view.name, case.width, case.height
        );
        if !seen.insert(group.clone()) {
            continue;
        }
        let (scene, _) = inputs.load_scene(mesh).map_err(|e| e.to_string())?;
        let id = renderer.load(&scene).map_err(|e| e.to_string())?;
        // The case as the run draws it; accuracy varies only its size,
        // sample count and texture filtering, on one thread and `tiled`.
        let mut base =
            crate::gate::runner::render_config::render_config(case, &scene.bounds, 1, case.timeout);
        base.threads = 1;
        base.pass = vkgate_renderer::PassKind::Tiled;
        let mut truth_cfg = base.clone();
        (truth_cfg.width, truth_cfg.height) = (case.width * 4, case.height * 4);
        truth_cfg.samples = max_samples;
        // No LOD bias: a +2 bias (each sample at the output pixel's level
        // of detail) filtered the texture twice, once by the mip level and
        // again by the downsample, and so favoured 1x rendering over
        // supersampling; it also needs samplerMipLodBias, which MoltenVK
        // targets lack.
        truth_cfg.texture_override = Some(TextureOverride {
            filter: TextureFilter::Mipmapped,
            lod_bias_milli: 0,
        });
        let truth = renderer
            .render(id, &truth_cfg)
            .map_err(|e| format!("{group}: ground truth: {e}"))?;
        let truth = box_downsample(truth.picture(), 4);
        // Budget → the simplified scene's upload and its triangle count.
        let mut simplified: std::collections::HashMap<usize, (vkgate_renderer::SceneId, usize)> =
            Default::default();
        let _ = suite;
        for &msaa in &msaa_levels {
            for scale in SCALES {
                for filter in FILTERS {
                    let (w, h) = (
                        ((case.width as f32) * scale) as u32,
                        ((case.height as f32) * scale) as u32,
                    );
                    let mut cfg = base.clone();
                    (cfg.width, cfg.height) = (w.max(1), h.max(1));
                    cfg.samples = msaa;
                    cfg.frames = repeat.max(1);
                    cfg.warmup = 1;
                    cfg.texture_override = Some(TextureOverride {
                        filter,
                        lod_bias_milli: 0,
                    });
                    let knobs = vec![
                        ("scale".to_owned(), scale.to_string()),
                        ("filter".to_owned(), filter.name().to_owned()),
                    ];
                    let (r, p) = score(renderer, id, &cfg, &truth, (&group, knobs), case)?;
                    results.push(r);
                    points.push(p);
                }
            }
            // Detail: fewer triangles at scale 1 with mipmapping, each
            // simplification uploaded once.
            let covered =
                detail::covered_samples(&scene, &base.camera, case.width, case.height, msaa);
            for detail in DETAILS {
                let Some(target) = detail::budget(detail, scene.triangle_count(), covered) else {
                    continue;
                };
                let (sid, drawn) = match simplified.get(&target) {
                    Some(&known) => known,
                    None => {
                        let s = detail::simplify(scene.clone(), target);
                        let drawn = s.scene.triangle_count();
                        let sid = renderer.load(&s.scene).map_err(|e| e.to_string())?;
                        simplified.insert(target, (sid, drawn));
                        (sid, drawn)
                    }
                };
                if drawn >= scene.triangle_count() {
                    // Nothing could be dropped (a box of UV islands): the
                    // point would repeat full detail's.
                    continue;
                }
                let mut cfg = base.clone();
                cfg.samples = msaa;
                cfg.frames = repeat.max(1);
                cfg.warmup = 1;
                cfg.texture_override = Some(TextureOverride {
                    filter: TextureFilter::Mipmapped,
                    lod_bias_milli: 0,
                });
                let knobs = vec![
                    ("scale".to_owned(), "1".to_owned()),
                    ("filter".to_owned(), "mipmapped".to_owned()),
                    ("detail".to_owned(), detail.to_string()),
                ];
                let (mut r, p) = score(renderer, sid, &cfg, &truth, (&group, knobs), case)?;
                r.metrics.insert("triangles".into(), drawn as f64);
                results.push(r);
                points.push(p);
            }
        }
        for (_, (sid, _)) in simplified.drain() {
            renderer.unload(sid);
        }
        renderer.unload(id);
    }
    Ok((results, points))
}

/// Renders `cfg`, scores it against `truth` (mean FLIP at the case's size)
/// and times it: one result and one chart point. The point is named by its
/// group (`fixture/view/WxH`), its MSAA level and its `knobs`, in order,
/// and carries them as its [`PointKey`], so that no reader parses the name.
fn score(
    renderer: &mut Renderer,
    id: vkgate_renderer::SceneId,
    cfg: &vkgate_renderer::RenderConfig,
    truth: &RgbaImage,
    (group, knobs): (&str, Vec<(String, String)>),
    case: &Case,
) -> Result<(CaseResult, Point), String> {
    let msaa = u32::from(cfg.samples);
    let mut name = format!("{group}/msaa-{msaa}");
    for (k, v) in &knobs {
        name.push_str(&format!("/{k}-{v}"));
    }
    let name = name.as_str();
    let frame = renderer
        .render(id, cfg)
        .map_err(|e| format!("{name}: {e}"))?;
    let picture = to_size(frame.picture(), case.width, case.height);
    let flip = Method::Flip(FlipParams {
        max_mean: 1.0,
        max_at_percentile: 1.0,
        percentile: 0.99,
    });
    let cmp = compare::compare(&flip, &picture, truth);
    let error = cmp.metrics.get("flip_mean").copied().unwrap_or(f64::NAN);
    let gpu: Vec<f64> = frame.timings.iter().filter_map(|t| t.gpu_ms).collect();
    let frame_ms: Vec<f64> = frame.timings.iter().map(|t| t.frame_ms).collect();
    let gpu_ms = crate::stats::median(&gpu)
        .or_else(|| crate::stats::median(&frame_ms))
        .unwrap_or(f64::NAN);
    let mut r = CaseResult::new(name, Outcome::Pass, Verdict::Pass);
    r.point = Some(PointKey {
        fixture: case.fixture.name.clone(),
        view: case.view.name.clone(),
        size: [case.width, case.height],
        msaa,
        knobs,
    });
    r.metrics.insert("ground_truth_flip_mean".into(), error);
    r.timings = Some(CaseTimings {
        gpu_ms: crate::stats::median(&gpu),
        samples: Some(Samples {
            gpu_ms: gpu,
            frame_ms,
            record_ms: vec![],
            ..Samples::default()
        }),
        ..CaseTimings::default()
    });
    let point = Point {
        name: name.to_string(),
        group: group.to_string(),
        error,
        gpu_ms,
    };
    Ok((r, point))
}

/// The table `vkgate accuracy` prints: per point, time, error, Pareto mark.
pub fn table(points: &[Point]) -> String {
    let front = pareto(points);
    let mut s = String::from(
        "| case | GPU ms (median) | mean FLIP vs ground truth | Pareto |\n|---|---:|---:|:---:|\n",
    );
    for (p, f) in points.iter().zip(front) {
        s += &format!(
            "| `{}` | {:.3} | {:.4} | {} |\n",
            p.name,
            p.gpu_ms,
            p.error,
            if f { "●" } else { "" }
        );
    }
    s
}

/// A run header for an accuracy run.
pub fn header(renderer: &Renderer, suite: &Suite) -> RunHeader {
    let mut h = RunHeader::new();
    h.vkgate_commit = Some(crate::gate::runner::header::COMMIT.to_string());
    h.suite = suite.path.display().to_string();
    h.device = crate::gate::runner::header::device_info(renderer.info());
    h.host = crate::gate::runner::header::host_info();
    h.validation.enabled = renderer.validation().is_some();
    h.validation.layer_version = renderer.validation().map(str::to_string);
    h
}

/// Results of an accuracy run, ready for the writers.
pub fn results(header: RunHeader, cases: Vec<CaseResult>, wall_ms: f64) -> Results {
    Results::new(header, cases, wall_ms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_downsample_averages_in_linear_light() {
        let img = RgbaImage::from_fn(2, 2, |x, y| {
            if (x + y) % 2 == 0 {
                image::Rgba([0, 0, 0, 255])
            } else {
                image::Rgba([255, 255, 255, 255])
            }
        });
        let d = box_downsample(&img, 2);
        assert_eq!(d.get_pixel(0, 0).0, [188, 188, 188, 255]); // linear 0.5
    }

    #[test]
    fn pareto_front_within_each_group() {
        let p = |n: &str, g: &str, e, t| Point {
            name: n.into(),
            group: g.into(),
            error: e,
            gpu_ms: t,
        };
        let pts = vec![
            p("a", "x", 0.1, 5.0),
            p("b", "x", 0.2, 2.0),
            p("c", "x", 0.3, 6.0),
            p("d", "y", 0.9, 9.0),
        ];
        assert_eq!(pareto(&pts), vec![true, true, false, true]);
    }
}
