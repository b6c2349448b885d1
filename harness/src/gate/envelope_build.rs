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
//! Each axis is swept alone over 5 values per dimension, then 128 joint
//! points are drawn from the product with a fixed seed. The references must
//! be this device's: the undisturbed render must equal each one bit for bit,
//! or that file is refused. Never built from another device's pictures.

use crate::gate::compare::envelope::{
    background_path, hi_path, lo_path, sidecar_path, silhouette_path, Envelope, HI_DIGEST,
    LO_DIGEST, SILHOUETTE_DIGEST,
};
use crate::gate::compare::{self, load_png};
use crate::gate::error::GateError;
use crate::gate::inputs::Inputs;
use crate::gate::runner::render_config::{render_config, sample_count, SceneCache, SceneSpec};
use crate::gate::suite::{Case, Suite};
use crate::stats::SplitMix64;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vkgate_renderer::{RenderConfig, Renderer, SampleCount, TextureFilter, TextureOverride};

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
const JOINT: usize = 128;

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
    c.variation.subpixel_jitter = v.jitter;
    c.variation.texel_offset = v.texel;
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
    Derived { silhouette_pixels: u64 },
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
    inputs: &Inputs,
) -> Result<BTreeMap<PathBuf, Built>, GateError> {
    let mut out = BTreeMap::new();
    let driver = renderer.info().driver.clone();
    let version = renderer.info().driver_version.clone();
    let mut scenes = SceneCache::new(inputs);
    for case in cases {
        if !case.is_canonical() || case.fixture.source.fault().is_some() {
            continue;
        }
        let rel = crate::gate::references::reference_path(suite, case);
        if out.contains_key(&rel) {
            continue;
        }
        if renderer
            .check_supported(&RenderConfig {
                samples: sample_count(case),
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
        let (id, bounds) = scenes.upload(renderer, &SceneSpec::of(case))?;
        let base = render_config(case, &bounds, 1, case.timeout);
        let mut env: Option<Envelope> = None;
        let mut refused = None;
        for (i, v) in variations().into_iter().enumerate() {
            let frame = renderer
                .render(id, &apply(&base, v))
                .map_err(GateError::drawing(&case.name, ""))?;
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
            return Err(GateError::Input(format!(
                "{}: validation: {}",
                case.name,
                errors.join(" | ")
            )));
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
                        .and_then(|()| compare::save_png(&hi_path(&reference_file), &env.hi))?;
                    let meta = serde_json::json!({
                        "reference_digest": crate::gate::compare::digest(&reference),
                        LO_DIGEST: compare::picture_digest(&env.lo),
                        HI_DIGEST: compare::picture_digest(&env.hi),
                        "case": case.name,
                        "variations": variations().len(),
                        "sweep": "sub-pixel jitter and texel offset -2/16..2/16 in 1/16 steps, LOD bias -0.5..0.5 in 0.25 steps; each axis alone, then 128 joint points",
                        "device": renderer.info().name,
                        "driver": driver,
                        "driver_version": version,
                        "vkgate_commit": crate::gate::runner::header::COMMIT,
                    });
                    let text = serde_json::to_string_pretty(&meta).unwrap_or_default() + "\n";
                    crate::results::write_atomic(&sidecar_path(&reference_file), text.as_bytes())?;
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
    let compare::Provenance {
        driver: d,
        driver_version: ver,
        ..
    } = compare::provenance(reference)?;
    (d != driver).then(|| {
        format!(
            "{} was blessed on {d} {ver}; envelopes are built only on the device that blessed \
             the references (this is {driver} {version})",
            reference.display()
        )
    })
}

/// The largest spread of the coverage pass's depth (blue, in levels of the
/// near..far range, sRGB-encoded) over a pixel's sub-pixels and their ring
/// that still counts as one surface: a continuous surface moves a few
/// levels at most across a pixel and a half unless it is seen nearly edge
/// on (then it is a silhouette, which is the safe side); a mesh folding
/// over itself within one draw (a block before a wall) jumps by many.
pub const DEPTH_STEP: u8 = 3;

/// The largest spread of the coverage pass's headlight (alpha) over a
/// pixel's sub-pixels and their ring that still counts as one face: two
/// faces meeting at a crease of one draw shade differently, and a resolve
/// blends them.
pub const SHADE_STEP: u8 = 2;

/// Which pixels of a 4x-resolution coverage picture (one flat red-green
/// per draw, the view depth in blue, the headlight in alpha; the clear
/// colour where nothing is drawn) show one surface only: a pixel is
/// interior when its 4x4 block and the sub-pixel ring around it show one
/// draw at depths within [`DEPTH_STEP`] and shades within [`SHADE_STEP`];
/// else it is on a silhouette (where draws meet, where a draw folds over
/// itself, or at a crease of a headlit draw).
pub fn interior_pixels(coverage: &image::RgbaImage, width: u32, height: u32) -> Vec<bool> {
    let (cw, ch) = coverage.dimensions();
    let mut out = vec![false; (width * height) as usize];
    for y in 0..height {
        for x in 0..width {
            let (x0, y0) = ((4 * x).saturating_sub(1), (4 * y).saturating_sub(1));
            let (x1, y1) = ((4 * x + 5).min(cw), (4 * y + 5).min(ch));
            let first = coverage.get_pixel(x0, y0).0;
            let (mut near, mut far) = (first[2], first[2]);
            let (mut dark, mut light) = (first[3], first[3]);
            let mut one_draw = true;
            for sy in y0..y1 {
                for sx in x0..x1 {
                    let p = coverage.get_pixel(sx, sy).0;
                    one_draw &= p[..2] == first[..2];
                    near = near.min(p[2]);
                    far = far.max(p[2]);
                    dark = dark.min(p[3]);
                    light = light.max(p[3]);
                }
            }
            out[(y * width + x) as usize] =
                one_draw && far - near <= DEPTH_STEP && light - dark <= SHADE_STEP;
        }
    }
    out
}

/// The share of each pixel's 4x4 sub-pixels in a 4x-resolution coverage
/// picture that show the clear colour, nothing drawn: grey `n * 255 / 16`
/// for n of 16 (0 where a draw covers the whole pixel, 255 where none
/// does), read back by [`crate::gate::compare::envelope::background_count`].
pub fn background_share(
    coverage: &image::RgbaImage,
    width: u32,
    height: u32,
    clear: [u8; 4],
) -> image::RgbaImage {
    let mut out = image::RgbaImage::from_pixel(width, height, image::Rgba([0, 0, 0, 255]));
    for (x, y, p) in out.enumerate_pixels_mut() {
        let mut n = 0u32;
        for sy in 4 * y..(4 * y + 4).min(coverage.height()) {
            for sx in 4 * x..(4 * x + 4).min(coverage.width()) {
                n += u32::from(coverage.get_pixel(sx, sy).0 == clear);
            }
        }
        let v = (n * 255 / 16) as u8;
        *p = image::Rgba([v, v, v, 255]);
    }
    out
}

/// The bounds of an MSAA level the blessing device lacks, from the envelopes
/// of levels it has. Interior pixels (one draw covers every sample) resolve
/// to their one shaded colour: the union of the sources' bounds there.
/// Silhouette pixels resolve to some blend of what meets there: the
/// per-channel hull of the sources' bounds over the 3x3 neighbourhood.
pub fn derive_bounds(sources: &[Envelope], interior: &[bool]) -> Option<Envelope> {
    let first = sources.first()?;
    let (w, h) = first.lo.dimensions();
    let union = Envelope::of(sources.iter().flat_map(|e| [&e.lo, &e.hi]))?;
    let mut out = union.clone();
    for y in 0..h {
        for x in 0..w {
            if interior[(y * w + x) as usize] {
                continue;
            }
            let (mut lo, mut hi) = ([255u8; 4], [0u8; 4]);
            for ny in y.saturating_sub(1)..(y + 2).min(h) {
                for nx in x.saturating_sub(1)..(x + 2).min(w) {
                    let (l, u) = (union.lo.get_pixel(nx, ny).0, union.hi.get_pixel(nx, ny).0);
                    for c in 0..4 {
                        lo[c] = lo[c].min(l[c]);
                        hi[c] = hi[c].max(u[c]);
                    }
                }
            }
            out.lo.put_pixel(x, y, image::Rgba(lo));
            out.hi.put_pixel(x, y, image::Rgba(hi));
        }
    }
    Some(out)
}

/// The MSAA levels a derivation writes (`targets`) and reads (`sources`).
pub struct Levels<'a> {
    pub targets: &'a [u32],
    pub sources: &'a [u32],
}

/// Derives the envelope of every `targets` MSAA level of the canonical
/// cases from the envelopes of the `sources` levels beside the references,
/// writing `msaa-N.lo.png`, `msaa-N.hi.png` and a sidecar that names the
/// source references and their digests (no reference picture).
pub fn derive(
    renderer: &mut Renderer,
    suite: &Suite,
    cases: &[&Case],
    references: &Path,
    levels: Levels<'_>,
    dry_run: bool,
    inputs: &Inputs,
) -> Result<BTreeMap<PathBuf, Built>, GateError> {
    let Levels { targets, sources } = levels;
    let mut out = BTreeMap::new();
    let mut scenes = SceneCache::new(inputs);
    for case in cases {
        if !case.is_canonical()
            || case.fixture.source.fault().is_some()
            || !targets.contains(&case.msaa)
        {
            continue;
        }
        let rel = crate::gate::references::reference_path(suite, case);
        if out.contains_key(&rel) {
            continue;
        }
        let target = references.join(&rel);
        let mut envs = vec![];
        let mut digests = serde_json::Map::new();
        let mut refused = None;
        for &s in sources {
            let mut src = (*case).clone();
            src.msaa = s;
            let path = references.join(crate::gate::references::reference_path(suite, &src));
            let loaded = load_png(&path).map_err(|e| e.to_string()).and_then(|img| {
                let d = crate::gate::compare::digest(&img);
                Envelope::load(&path, &img, case.width, case.height)
                    .map(|e| (e, d))
                    .map_err(|e| e.to_string())
            });
            match loaded {
                Ok((e, d)) => {
                    envs.push(e);
                    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
                    digests.insert(name.unwrap_or_default(), d.into());
                }
                Err(why) => {
                    refused = Some(format!(
                        "cannot derive {} from MSAA {s}: {why}",
                        rel.display()
                    ))
                }
            }
        }
        if let Some(why) = refused {
            out.insert(rel, Built::Refused(why));
            continue;
        }
        // The coverage pass: which draw covers each of 4x4 sub-pixels.
        let (id, bounds) = scenes.upload(renderer, &SceneSpec::of(case))?;
        let mut cfg = render_config(case, &bounds, 1, case.timeout);
        (cfg.width, cfg.height) = (case.width * 4, case.height * 4);
        cfg.samples = SampleCount::X1;
        cfg.pass = vkgate_renderer::PassKind::Tiled;
        cfg.variation.draw_ids = true;
        let coverage = renderer
            .render(id, &cfg)
            .map_err(GateError::drawing(&case.name, "coverage pass: "))?;
        let interior = interior_pixels(coverage.picture(), case.width, case.height);
        let background = background_share(coverage.picture(), case.width, case.height, cfg.clear);
        let Some(env) = derive_bounds(&envs, &interior) else {
            out.insert(rel, Built::Refused("no source envelope".into()));
            continue;
        };
        let silhouette = interior.iter().filter(|i| !**i).count() as u64;
        if !dry_run {
            let mut mask =
                image::RgbaImage::from_pixel(case.width, case.height, image::Rgba([0, 0, 0, 255]));
            for (p, inside) in mask.pixels_mut().zip(&interior) {
                if !inside {
                    *p = image::Rgba([255, 255, 255, 255]);
                }
            }
            compare::save_png(&lo_path(&target), &env.lo)
                .and_then(|()| compare::save_png(&hi_path(&target), &env.hi))
                .and_then(|()| compare::save_png(&silhouette_path(&target), &mask))
                .and_then(|()| compare::save_png(&background_path(&target), &background))?;
            let meta = serde_json::json!({
                "derived": true,
                "sources": digests,
                "case": case.name,
                "rule": "interior pixels (one draw at one depth over the 4x4 sub-pixels and their ring): union of the sources' bounds; silhouette pixels (white in the .silhouette.png): their hull over the 3x3 neighbourhood; .background.png: the share of each pixel's 4x4 sub-pixels that show the clear colour (grey 0..255 for 0..16)",
                "silhouette_pixels": silhouette,
                "background_digest": compare::digest(&background),
                LO_DIGEST: compare::picture_digest(&env.lo),
                HI_DIGEST: compare::picture_digest(&env.hi),
                SILHOUETTE_DIGEST: compare::picture_digest(&mask),
                "device": renderer.info().name,
                "driver": renderer.info().driver,
                "driver_version": renderer.info().driver_version,
                "vkgate_commit": crate::gate::runner::header::COMMIT,
            });
            let text = serde_json::to_string_pretty(&meta).unwrap_or_default() + "\n";
            crate::results::write_atomic(&sidecar_path(&target), text.as_bytes())?;
        }
        out.insert(
            rel,
            Built::Derived {
                silhouette_pixels: silhouette,
            },
        );
    }
    let errors = renderer.take_validation_errors();
    if !errors.is_empty() {
        return Err(GateError::Input(format!(
            "validation: {}",
            errors.join(" | ")
        )));
    }
    Ok(out)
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

    #[test]
    fn interior_pixels_are_those_one_draw_covers_with_a_ring() {
        // 4x coverage of a 4x4 picture: draw A on the left 8 columns, B right.
        let mut cov = image::RgbaImage::from_pixel(16, 16, image::Rgba([1, 1, 1, 255]));
        for y in 0..16 {
            for x in 8..16 {
                cov.put_pixel(x, y, image::Rgba([2, 2, 2, 255]));
            }
        }
        let interior = interior_pixels(&cov, 4, 4);
        // Columns 1 and 2 touch the seam (through the ring), 0 and 3 do not.
        for y in 0..4 {
            assert_eq!(&interior[y * 4..y * 4 + 4], &[true, false, false, true]);
        }
    }

    #[test]
    fn silhouettes_take_the_hull_of_their_neighbourhood() {
        let mut a = image::RgbaImage::from_pixel(3, 1, image::Rgba([0, 0, 0, 255]));
        a.put_pixel(2, 0, image::Rgba([200, 100, 50, 255]));
        let env = Envelope::of([&a]).unwrap();
        let d = derive_bounds(&[env], &[true, false, true]).unwrap();
        assert_eq!(
            d.lo.get_pixel(0, 0).0,
            [0, 0, 0, 255],
            "interior keeps its bounds"
        );
        assert_eq!(
            d.hi.get_pixel(1, 0).0,
            [200, 100, 50, 255],
            "the silhouette spans both"
        );
        assert_eq!(d.lo.get_pixel(1, 0).0, [0, 0, 0, 255]);
        assert_eq!(d.hi.get_pixel(2, 0).0, [200, 100, 50, 255]);
    }
}
