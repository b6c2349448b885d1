//! `vkgate envelope`: builds the per-pixel bounds (`msaa-N.lo.png`,
//! `msaa-N.hi.png`) beside each reference, from renders of its canonical
//! case on the canonical device under every legal variation the Vulkan
//! specification leaves to an implementation:
//!
//! - **sub-pixel position**: the whole picture shifted by up to ±2/16 pixel
//!   on each axis (4 sub-pixel bits, the minimum `subPixelPrecisionBits`;
//!   also stands in for implementation-chosen sample positions);
//! - **sub-texel coordinate**: every texture coordinate moved by up to
//!   ±2/16 texel of the level sampled (4 `subTexelPrecisionBits`, the
//!   minimum, at the level actually sampled);
//! - **level of detail**: a LOD bias of ±0.5 (the scale factor may be
//!   computed from the per-axis maximum or sum of the derivatives instead of
//!   their length: up to a factor of √2 either way, half a level).
//!
//! Each axis is swept alone over 5 values per dimension, then 32 joint
//! points are drawn from the product with a fixed seed. The references must
//! be this device's: the undisturbed render must equal each one bit for bit,
//! or that file is refused. Never built from another device's pictures.

use crate::compare::envelope::{hi_path, lo_path, sidecar_path, Envelope};
use crate::compare::{self, load_png};
use crate::runner::render_config::{render_config, SceneSpec};
use crate::stats::SplitMix64;
use crate::suite::{Case, Suite};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vkgate_renderer::{RenderConfig, Renderer, TextureFilter, TextureOverride};

/// One legal variation of a render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variation {
    /// Pixels.
    pub jitter: [f32; 2],
    /// Texels of the level sampled.
    pub texel: [f32; 2],
    /// Thousandths of a level.
    pub lod_milli: i32,
}

const STEPS: [f32; 5] = [-2.0 / 16.0, -1.0 / 16.0, 0.0, 1.0 / 16.0, 2.0 / 16.0];
const LODS: [i32; 5] = [-500, -250, 0, 250, 500];
/// Joint points drawn from the product of the three axes.
const JOINT: usize = 32;

const NONE: Variation = Variation {
    jitter: [0.0, 0.0],
    texel: [0.0, 0.0],
    lod_milli: 0,
};

/// The variations of an envelope, in a fixed order, the undisturbed render
/// first.
pub fn variations() -> Vec<Variation> {
    let mut out = vec![NONE];
    let grid = || {
        STEPS
            .iter()
            .flat_map(|&x| STEPS.iter().map(move |&y| [x, y]))
    };
    for j in grid().filter(|j| *j != [0.0, 0.0]) {
        out.push(Variation { jitter: j, ..NONE });
    }
    for t in grid().filter(|t| *t != [0.0, 0.0]) {
        out.push(Variation { texel: t, ..NONE });
    }
    for l in LODS.into_iter().filter(|&l| l != 0) {
        out.push(Variation {
            lod_milli: l,
            ..NONE
        });
    }
    let mut rng = SplitMix64::new(0x656e_7665_6c6f_7065);
    let mut pick = |n: usize| rng.below(n);
    for _ in 0..JOINT {
        out.push(Variation {
            jitter: [STEPS[pick(5)], STEPS[pick(5)]],
            texel: [STEPS[pick(5)], STEPS[pick(5)]],
            lod_milli: LODS[pick(5)],
        });
    }
    out
}

/// `cfg` under variation `v`.
pub fn apply(cfg: &RenderConfig, v: Variation) -> RenderConfig {
    let mut c = cfg.clone();
    c.subpixel_jitter = v.jitter;
    c.texel_offset = v.texel;
    if v.lod_milli != 0 {
        c.texture_override = Some(TextureOverride {
            filter: TextureFilter::AsFile,
            lod_bias_milli: v.lod_milli,
        });
    }
    c
}

/// What `vkgate envelope` did to one reference file.
#[derive(Clone, Debug, PartialEq)]
pub enum Built {
    Written { widened_pixels: u64 },
    Refused(String),
}

/// Builds the envelope of every reference the canonical cases of `cases`
/// name. Returns, per reference path (relative to `references`), what was
/// done.
pub fn build(
    renderer: &mut Renderer,
    suite: &Suite,
    cases: &[&Case],
    references: &Path,
    dry_run: bool,
) -> Result<BTreeMap<PathBuf, Built>, String> {
    let mut out = BTreeMap::new();
    let driver = renderer.info().driver.clone();
    let version = renderer.info().driver_version.clone();
    let mut scenes: BTreeMap<String, (vkgate_renderer::SceneId, vkgate_renderer::scene::Aabb)> =
        BTreeMap::new();
    for case in cases {
        if !case.is_canonical() || case.fixture.source.fault().is_some() {
            continue;
        }
        let rel = crate::runner::execute::reference_path(suite, case);
        if out.contains_key(&rel) {
            continue;
        }
        if renderer
            .check_supported(&RenderConfig {
                samples: case.msaa,
                pass: case.pass,
                ..RenderConfig::new(case.width, case.height)
            })
            .is_err()
        {
            continue; // the blessing device cannot draw it: derived elsewhere
        }
        let reference_file = references.join(&rel);
        let reference = match load_png(&reference_file) {
            Ok(r) => r,
            Err(e) => {
                out.insert(rel, Built::Refused(e.to_string()));
                continue;
            }
        };
        if let Some(why) = blessed_elsewhere(&reference_file, &driver, &version) {
            out.insert(rel, Built::Refused(why));
            continue;
        }
        let spec = SceneSpec::of(&case.fixture.source);
        let key = format!("{spec:?}");
        if !scenes.contains_key(&key) {
            let scene = spec.load()?;
            let id = renderer
                .load_chunked(&scene, spec.per_chunk(&scene))
                .map_err(|e| e.to_string())?;
            scenes.insert(key.clone(), (id, scene.bounds));
        }
        let (id, bounds) = scenes[&key];
        let base = render_config(case, &bounds, 1, case.timeout);
        let mut env: Option<Envelope> = None;
        let mut refused = None;
        for (i, v) in variations().into_iter().enumerate() {
            let frame = renderer
                .render(id, &apply(&base, v))
                .map_err(|e| format!("{}: {e}", case.name))?;
            let picture = frame.picture();
            if i == 0 && *picture != reference {
                refused = Some(format!(
                    "{}: this device draws {} pixels differently from the reference; \
                     an envelope is built only on the device that blessed it",
                    reference_file.display(),
                    compare::differing_pixels(picture, &reference)
                ));
                break;
            }
            env = match env {
                None => Envelope::of([picture]),
                Some(e) => Envelope::of([&e.lo, &e.hi, picture]),
            };
        }
        let errors = renderer.take_validation_errors();
        if !errors.is_empty() {
            return Err(format!("{}: validation: {}", case.name, errors.join(" | ")));
        }
        let built = match (refused, env) {
            (Some(why), _) => Built::Refused(why),
            (None, None) => Built::Refused("no picture".into()),
            (None, Some(env)) => {
                let widened = env
                    .lo
                    .as_raw()
                    .chunks_exact(4)
                    .zip(env.hi.as_raw().chunks_exact(4))
                    .filter(|(l, h)| l != h)
                    .count() as u64;
                if !dry_run {
                    compare::save_png(&lo_path(&reference_file), &env.lo)
                        .and_then(|()| compare::save_png(&hi_path(&reference_file), &env.hi))
                        .map_err(|e| e.to_string())?;
                    let meta = serde_json::json!({
                        "reference_digest": crate::runner::execute::digest(&reference),
                        "case": case.name,
                        "variations": variations().len(),
                        "sweep": "sub-pixel jitter and texel offset -2/16..2/16 in 1/16 steps, LOD bias -0.5..0.5 in 0.25 steps; each axis alone, then 32 joint points",
                        "device": renderer.info().name,
                        "driver": driver,
                        "driver_version": version,
                        "vkgate_commit": crate::runner::header::COMMIT,
                    });
                    let text = serde_json::to_string_pretty(&meta).unwrap_or_default() + "\n";
                    crate::results::write_atomic(&sidecar_path(&reference_file), text.as_bytes())
                        .map_err(|e| e.to_string())?;
                }
                Built::Written {
                    widened_pixels: widened,
                }
            }
        };
        out.insert(rel, built);
    }
    Ok(out)
}

/// Why the reference's provenance says another driver blessed it, if so.
fn blessed_elsewhere(reference: &Path, driver: &str, version: &str) -> Option<String> {
    let sidecar = reference.with_extension("png.json");
    let text = std::fs::read_to_string(&sidecar).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let (d, ver) = (
        v["driver"].as_str()?,
        v["driver_version"].as_str().unwrap_or(""),
    );
    if d != driver {
        return Some(format!(
            "{} was blessed on {d} {ver}; envelopes are built only on the device that blessed \
             the references (this is {driver} {version})",
            reference.display()
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_is_fixed_and_starts_undisturbed() {
        let v = variations();
        assert_eq!(v[0], NONE);
        assert_eq!(v.len(), 1 + 24 + 24 + 4 + JOINT);
        assert_eq!(v, variations(), "deterministic");
        assert!(v
            .iter()
            .all(|x| x.jitter.iter().chain(&x.texel).all(|d| d.abs() <= 0.125)));
        assert!(v.iter().all(|x| x.lod_milli.abs() <= 500));
    }
}
