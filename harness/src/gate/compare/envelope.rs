//! `envelope`: the picture must lie, pixel by pixel, inside the bounds that
//! the blessing device drew under every legal variation of the render
//! (sub-pixel position, sub-texel coordinate, level of detail; see
//! `crate::gate::envelope_build`), widened by a stated constant.
//!
//! # Semantics
//!
//! Beside each reference `msaa-N.png` lie `msaa-N.lo.png` and
//! `msaa-N.hi.png`: per pixel and channel, the smallest and the largest
//! value any variation drew. A pixel position is *inside* when every channel
//! of the actual pixel lies in `[lo - slack, hi + slack]`.
//!
//! With `allow_shift`, a position that is not inside may still pass as
//! *shifted* when the actual pixel lies inside the bounds of one of its
//! eight neighbours: a silhouette that moved by a pixel, which rasterisation
//! rules allow beyond the sub-pixel sweep. At most `max_shifted_fraction` of
//! all pixels may pass that way, and at most `max_failing_pixels` may fail.
//!
//! The bounds are only ever built from the canonical device's own renders,
//! never from another device's pictures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use image::RgbaImage;

use super::{Comparison, ImageFileError};
use serde::{Deserialize, Serialize};

/// The tolerance of an envelope comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeParams {
    /// How far beyond the bounds a channel may lie (0..=255).
    pub slack: u8,
    /// Positions allowed to fail even after the 1-pixel shift.
    #[serde(default)]
    pub max_failing_pixels: u64,
    /// The largest excess beyond the widened bounds any failing position may
    /// have: a few grossly wrong pixels fail even within the count. Default
    /// 255 (no limit).
    #[serde(default = "default_max_excess")]
    pub max_excess: u8,
    /// Whether a position may pass inside a neighbour's bounds. Default true.
    #[serde(default = "default_true")]
    pub allow_shift: bool,
    /// Largest fraction (0..=1) of all pixels that may pass only through the
    /// shift. Default 0.02.
    #[serde(default = "default_max_shifted_fraction")]
    pub max_shifted_fraction: f64,
    /// At MSAA above 1: the smallest fraction (0..=1) of the wide pixels
    /// (see [`intermediate_fraction`]) whose value must lie between their
    /// bounds, as a resolve of several samples leaves a silhouette. A
    /// resolve that returns one sample leaves pure colours, which lie at
    /// the ends of a silhouette's hull. Default 0 (not checked).
    #[serde(default)]
    pub min_intermediate_fraction: f64,
    /// At 4 samples and more, on a derived envelope: the largest fraction
    /// (0..=1) of the edge pixels (see [`clear_edge_fraction`]) whose value
    /// is the clear colour. A resolve that returns one sample leaves the
    /// clear colour wherever that sample missed the mesh: about half the
    /// edge pixels. Default 1 (not checked).
    #[serde(default = "default_one")]
    pub max_clear_edge_fraction: f64,
    /// Where this tolerance came from (a calibration, a report): for the
    /// people who read the manifest, never read by the comparison.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

/// A pixel is *wide* where some channel's bounds span at least this much:
/// a silhouette (or a sharp texture edge that the legal variations move).
pub const WIDE_SPAN: u8 = 48;

/// The fraction of wide pixels is judged only where there are at least
/// this many (a picture with almost no silhouette says nothing).
pub const MIN_WIDE_PIXELS: u64 = 32;

/// Of the wide silhouette pixels of a derived `env` (a channel's bounds
/// span at least [`WIDE_SPAN`]): how many there are, and the fraction whose
/// value lies in the middle of that channel's bounds (at least an eighth
/// of the span from either end), as a blend of the colours that meet there
/// does. None for an envelope without silhouettes (blessed from renders:
/// its bounds already hold the blends).
pub fn intermediate_fraction(actual: &RgbaImage, env: &Envelope) -> Option<(u64, f64)> {
    let silhouette = env.silhouette.as_ref()?.as_raw();
    let (lo, hi, px) = (env.lo.as_raw(), env.hi.as_raw(), actual.as_raw());
    let (mut wide, mut between) = (0u64, 0u64);
    for i in (0..lo.len().min(px.len()).min(silhouette.len())).step_by(4) {
        if silhouette[i] < 128 {
            continue;
        }
        let widest = (0..3).max_by_key(|&c| hi[i + c].saturating_sub(lo[i + c]));
        let Some(c) = widest else { continue };
        let span = hi[i + c].saturating_sub(lo[i + c]);
        if span < WIDE_SPAN {
            continue;
        }
        wide += 1;
        let margin = span / 8;
        let v = px[i + c];
        if v >= lo[i + c] + margin && v <= hi[i + c] - margin {
            between += 1;
        }
    }
    Some((wide, share(between, wide)))
}

/// An *edge pixel* is one where the clear colour shows on this many of its
/// 4x4 sub-pixels, at least and at most: the mesh and the background each
/// cover about a third or more, so any resolve of 4 samples or more blends
/// them.
pub const EDGE_CLEAR_SUBPIXELS: std::ops::RangeInclusive<u8> = 5..=11;

/// The clear-edge fraction is judged from this many samples a pixel:
/// two samples may both miss a mesh edge that runs along their diagonal.
pub const CLEAR_EDGE_MIN_SAMPLES: u32 = 4;

/// The clear-edge fraction is judged only where there are at least this
/// many edge pixels.
pub const MIN_EDGE_PIXELS: u64 = 32;

/// A neighbour's bounds hold the clear colour (or its post-processed
/// value) when the clear colour covers all of it and its bounds span at
/// most this much in every channel.
const CLEAR_SPAN: u8 = 6;

/// An edge pixel is judged only where its own bounds (the hull of what
/// the blessing device drew around it) reach at least this far outside
/// the clear colour's bounds in some channel: where the mesh nearby is
/// nearly as dark as the background, a correct blend may lie within the
/// slack of the clear colour too. With 5 of 16 sub-pixels on a mesh 32
/// levels away, a blend lies 10 levels off.
pub const EDGE_CONTRAST: u8 = 32;

/// Of the edge pixels of a derived `env` (where the coverage pass saw the
/// clear colour on [`EDGE_CLEAR_SUBPIXELS`] of 16 sub-pixels, with a pixel
/// of clear colour within two pixels to take its bounds from, and its own
/// bounds reaching [`EDGE_CONTRAST`] beyond them): how many there are, and
/// the fraction whose value lies within `slack` of that clear pixel's
/// bounds, as if no sample had hit the mesh. None for an envelope without
/// a background share (blessed from renders).
pub fn clear_edge_fraction(actual: &RgbaImage, env: &Envelope, slack: u8) -> Option<(u64, f64)> {
    let background = env.background.as_ref()?;
    let (w, h) = background.dimensions();
    if actual.dimensions() != (w, h) {
        return None;
    }
    let count = |x: u32, y: u32| background_count(background.get_pixel(x, y).0[0]);
    let is_clear = |x: u32, y: u32| {
        let (lo, hi) = (env.lo.get_pixel(x, y).0, env.hi.get_pixel(x, y).0);
        count(x, y) == 16 && (0..3).all(|c| hi[c] - lo[c] <= CLEAR_SPAN)
    };
    let (mut edges, mut clear) = (0u64, 0u64);
    for y in 0..h {
        for x in 0..w {
            if !EDGE_CLEAR_SUBPIXELS.contains(&count(x, y)) {
                continue;
            }
            let near = (y.saturating_sub(2)..(y + 3).min(h))
                .flat_map(|ny| (x.saturating_sub(2)..(x + 3).min(w)).map(move |nx| (nx, ny)))
                .filter(|&(nx, ny)| is_clear(nx, ny))
                .min_by_key(|&(nx, ny)| nx.abs_diff(x) + ny.abs_diff(y));
            let Some((nx, ny)) = near else { continue };
            let (lo, hi) = (env.lo.get_pixel(nx, ny).0, env.hi.get_pixel(nx, ny).0);
            let (own_lo, own_hi) = (env.lo.get_pixel(x, y).0, env.hi.get_pixel(x, y).0);
            let contrast = (0..3)
                .map(|c| {
                    own_hi[c]
                        .saturating_sub(hi[c])
                        .max(lo[c].saturating_sub(own_lo[c]))
                })
                .max()
                .unwrap_or(0);
            if contrast < EDGE_CONTRAST {
                continue;
            }
            edges += 1;
            let px = actual.get_pixel(x, y).0;
            if (0..3).all(|c| {
                px[c] >= lo[c].saturating_sub(slack) && px[c] <= hi[c].saturating_add(slack)
            }) {
                clear += 1;
            }
        }
    }
    Some((edges, share(clear, edges)))
}

/// `part` of `of` as a fraction, 0 of nothing.
fn share(part: u64, of: u64) -> f64 {
    if of == 0 {
        0.0
    } else {
        part as f64 / of as f64
    }
}

pub use super::envelope_checks::background_count;

fn default_one() -> f64 {
    1.0
}

fn default_max_excess() -> u8 {
    u8::MAX
}

fn default_true() -> bool {
    true
}

fn default_max_shifted_fraction() -> f64 {
    0.02
}

/// Per-pixel bounds of a reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    pub lo: RgbaImage,
    pub hi: RgbaImage,
    /// A derived envelope's silhouette pixels (white in
    /// `msaa-N.silhouette.png`): where the coverage pass saw draws meet or
    /// a draw fold over itself, and a resolve must blend. None for an
    /// envelope blessed from renders, whose bounds hold the blends.
    pub silhouette: Option<RgbaImage>,
    /// A derived envelope's share of clear colour per pixel
    /// (`msaa-N.background.png`, see [`background_count`]). None for an
    /// envelope blessed from renders.
    pub background: Option<RgbaImage>,
    /// How far the bounds reach beyond what explains them, as measured
    /// when they were loaded (`vkgate envelope --check` prints it). None for
    /// bounds made here ([`Envelope::of`]).
    pub widths: Option<super::envelope_checks::Widths>,
}

/// `msaa-8.png` → `msaa-8.background.png` (derived envelopes).
pub fn background_path(reference: &Path) -> PathBuf {
    reference.with_extension("background.png")
}

/// `msaa-2.png` → `msaa-2.silhouette.png` (derived envelopes).
pub fn silhouette_path(reference: &Path) -> PathBuf {
    reference.with_extension("silhouette.png")
}

/// `msaa-4.png` → `msaa-4.lo.png`.
pub fn lo_path(reference: &Path) -> PathBuf {
    reference.with_extension("lo.png")
}

/// `msaa-4.png` → `msaa-4.envelope.json`: how the bounds were made, and the
/// digest of the reference they belong to.
pub fn sidecar_path(reference: &Path) -> PathBuf {
    reference.with_extension("envelope.json")
}

/// `msaa-4.png` → `msaa-4.hi.png`.
pub fn hi_path(reference: &Path) -> PathBuf {
    reference.with_extension("hi.png")
}

/// Why an envelope cannot be used; names the file.
#[derive(Debug, thiserror::Error)]
pub enum EnvelopeError {
    #[error("no envelope {}: build it with `vkgate envelope` on the canonical device", .0.display())]
    Missing(PathBuf),
    #[error("bad envelope: {0}")]
    Bad(#[from] ImageFileError),
    #[error("bad envelope {}: {} pixel channels have lo above hi", .path.display(), .count)]
    Inverted { path: PathBuf, count: u64 },
    #[error("bad envelope {}: {}", .0.display(), .1)]
    Sidecar(PathBuf, String),
    #[error("stale envelope {}: it was built for another picture than the reference {}; rebuild it with `vkgate envelope` on the canonical device", .sidecar.display(), .reference.display())]
    Stale {
        sidecar: PathBuf,
        reference: PathBuf,
    },
    /// A file of the envelope whose pixels are not the ones its sidecar
    /// recorded when it was built.
    #[error("stale envelope {}: its pixels are not those {} records (digest {}, recorded {}); rebuild it with `vkgate envelope` on the canonical device", .file.display(), .sidecar.display(), .found, .recorded)]
    Changed {
        file: PathBuf,
        sidecar: PathBuf,
        found: String,
        recorded: String,
    },
    /// Bounds that what they bound does not explain
    /// ([`super::envelope_checks`]).
    #[error("bad envelope {}: {}", .file.display(), .why)]
    Unexplained {
        file: PathBuf,
        why: super::envelope_checks::Unexplained,
    },
}

/// The sidecar fields that record the BLAKE3 digests
/// ([`super::picture_digest`]) of the envelope's own pictures.
pub const LO_DIGEST: &str = "lo_digest";
pub const HI_DIGEST: &str = "hi_digest";
pub const SILHOUETTE_DIGEST: &str = "silhouette_digest";

/// Checks that `img`, read from `file`, is the picture the sidecar records
/// under `field`.
fn check_digest(
    sidecar: &Path,
    meta: &serde_json::Value,
    field: &str,
    file: &Path,
    img: &RgbaImage,
) -> Result<(), EnvelopeError> {
    let Some(recorded) = meta[field].as_str() else {
        return Err(EnvelopeError::Sidecar(
            sidecar.to_owned(),
            format!("no {field} (written by a vkgate that did not record it); rebuild it with `vkgate envelope` on the canonical device"),
        ));
    };
    let found = super::picture_digest(img);
    if found != recorded {
        return Err(EnvelopeError::Changed {
            file: file.to_owned(),
            sidecar: sidecar.to_owned(),
            found,
            recorded: recorded.to_owned(),
        });
    }
    Ok(())
}

impl Envelope {
    /// Reads the bounds beside `reference` (the picture read from
    /// `reference_path`), checking their size, their order, that they were
    /// built for this reference (its digest, as the sidecar records it),
    /// that they are the pictures the sidecar records, and that the
    /// reference explains them ([`super::envelope_checks`]).
    pub fn load(
        reference_path: &Path,
        reference: &RgbaImage,
        width: u32,
        height: u32,
    ) -> Result<Envelope, EnvelopeError> {
        let (sidecar, meta) = read_sidecar(reference_path)?;
        let Some(built_for) = meta["reference_digest"].as_str() else {
            return Err(EnvelopeError::Sidecar(
                sidecar,
                "no reference_digest".into(),
            ));
        };
        if built_for != super::digest(reference) {
            return Err(EnvelopeError::Stale {
                sidecar,
                reference: reference_path.to_owned(),
            });
        }
        let mut env = read_bounds(reference_path, width, height)?;
        env.check_digests(reference_path, &sidecar, &meta)?;
        let unexplained = |why| EnvelopeError::Unexplained {
            file: lo_path(reference_path),
            why,
        };
        if let Some(why) =
            super::envelope_checks::uncontained(&env.lo, &env.hi, reference, |_| true)
        {
            return Err(unexplained(why));
        }
        let widths = super::envelope_checks::widths(&env.lo, &env.hi, &[reference], None);
        widths.judge().map_err(unexplained)?;
        env.widths = Some(widths);
        Ok(env)
    }

    /// The digests of `lo` and `hi` against the sidecar's.
    fn check_digests(
        &self,
        reference: &Path,
        sidecar: &Path,
        meta: &serde_json::Value,
    ) -> Result<(), EnvelopeError> {
        check_digest(sidecar, meta, LO_DIGEST, &lo_path(reference), &self.lo)?;
        check_digest(sidecar, meta, HI_DIGEST, &hi_path(reference), &self.hi)
    }

    /// Reads a derived envelope (an MSAA level the blessing device lacks):
    /// its sidecar names the references it was derived from, with their
    /// digests, which must still match the files beside it; its pictures
    /// must be those the sidecar records, the sources' references must lie
    /// inside them off the silhouette, and the sources' own envelopes
    /// (loaded and checked as a run loads them) must explain them
    /// ([`super::envelope_checks`]).
    pub fn load_derived(
        reference: &Path,
        width: u32,
        height: u32,
    ) -> Result<Envelope, EnvelopeError> {
        let (sidecar, meta) = read_sidecar(reference)?;
        let bad = |why: &str| EnvelopeError::Sidecar(sidecar.clone(), why.into());
        if meta["derived"] != serde_json::Value::Bool(true) {
            return Err(bad(
                "not a derived envelope, and its reference picture is missing",
            ));
        }
        let sources = meta["sources"]
            .as_object()
            .ok_or_else(|| bad("no sources"))?;
        let mut source_pictures = vec![];
        let mut source_bounds = vec![];
        for (file, digest) in sources {
            let source = reference.with_file_name(file);
            let img = super::load_reference(&source, width, height)?;
            if Some(super::digest(&img).as_str()) != digest.as_str() {
                return Err(EnvelopeError::Stale {
                    sidecar: sidecar.clone(),
                    reference: source,
                });
            }
            // The sources' own envelopes, checked as a run checks them:
            // the derived bounds must be explained by theirs.
            let env = Envelope::load(&source, &img, width, height)?;
            source_bounds.extend([env.lo, env.hi]);
            source_pictures.push(img);
        }
        if source_pictures.is_empty() {
            return Err(bad("no sources"));
        }
        let mut env = read_bounds(reference, width, height)?;
        env.check_digests(reference, &sidecar, &meta)?;
        let read = |path: PathBuf| match super::load_reference(&path, width, height) {
            Ok(img) => Ok(img),
            Err(ImageFileError::Missing { .. }) => Err(EnvelopeError::Missing(path)),
            Err(e) => Err(EnvelopeError::Bad(e)),
        };
        let silhouette = read(silhouette_path(reference))?;
        check_digest(
            &sidecar,
            &meta,
            SILHOUETTE_DIGEST,
            &silhouette_path(reference),
            &silhouette,
        )?;
        let background = read(background_path(reference))?;
        // The share of clear colour decides which pixels are judged: a
        // stale or blank one would silently judge none.
        if meta["background_digest"].as_str() != Some(super::digest(&background).as_str()) {
            return Err(EnvelopeError::Stale {
                sidecar,
                reference: background_path(reference),
            });
        }
        let on_silhouette: Vec<bool> = silhouette.pixels().map(|p| p.0[0] >= 128).collect();
        let unexplained = |file: PathBuf| move |why| EnvelopeError::Unexplained { file, why };
        super::envelope_checks::silhouette_holds_the_edges(&on_silhouette, &background)
            .map_err(unexplained(silhouette_path(reference)))?;
        for source in &source_pictures {
            if let Some(why) =
                super::envelope_checks::uncontained(&env.lo, &env.hi, source, |i| !on_silhouette[i])
            {
                return Err(unexplained(lo_path(reference))(why));
            }
        }
        let bounds: Vec<&RgbaImage> = source_bounds.iter().collect();
        let widths =
            super::envelope_checks::widths(&env.lo, &env.hi, &bounds, Some(&on_silhouette));
        widths
            .judge_derived()
            .map_err(unexplained(lo_path(reference)))?;
        env.widths = Some(widths);
        env.silhouette = Some(silhouette);
        env.background = Some(background);
        Ok(env)
    }

    /// The bounds of a set of pictures of one size (at least one).
    pub fn of<'a>(pictures: impl IntoIterator<Item = &'a RgbaImage>) -> Option<Envelope> {
        let mut it = pictures.into_iter();
        let first = it.next()?;
        let (mut lo, mut hi) = (first.clone(), first.clone());
        for p in it {
            if p.dimensions() != first.dimensions() {
                return None;
            }
            for ((l, h), v) in lo.iter_mut().zip(hi.iter_mut()).zip(p.as_raw()) {
                *l = (*l).min(*v);
                *h = (*h).max(*v);
            }
        }
        Some(Envelope {
            lo,
            hi,
            silhouette: None,
            background: None,
            widths: None,
        })
    }

    /// How far `px` lies outside the bounds at `i` (0 inside), the largest
    /// channel excess beyond `slack`.
    fn excess(&self, i: usize, px: &[u8], slack: u8) -> u8 {
        let (lo, hi) = (
            &self.lo.as_raw()[i * 4..i * 4 + 4],
            &self.hi.as_raw()[i * 4..i * 4 + 4],
        );
        (0..4)
            .map(|c| {
                let below = lo[c].saturating_sub(slack).saturating_sub(px[c]);
                let above = px[c].saturating_sub(hi[c].saturating_add(slack));
                below.max(above)
            })
            .max()
            .unwrap_or(0)
    }
}

/// The sidecar beside `reference`, parsed; a missing one is a missing
/// envelope.
fn read_sidecar(reference: &Path) -> Result<(PathBuf, serde_json::Value), EnvelopeError> {
    let sidecar = sidecar_path(reference);
    let text = match super::png_io::read_sidecar_text(&sidecar) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(EnvelopeError::Missing(sidecar))
        }
        Err(e) => return Err(EnvelopeError::Sidecar(sidecar, e.to_string())),
    };
    match serde_json::from_str(&text) {
        Ok(meta) => Ok((sidecar, meta)),
        Err(e) => Err(EnvelopeError::Sidecar(sidecar, e.to_string())),
    }
}

/// The lo and hi pictures beside `reference`, of the case's size, with no
/// channel whose lower bound lies above its upper one.
fn read_bounds(reference: &Path, width: u32, height: u32) -> Result<Envelope, EnvelopeError> {
    let read = |p: PathBuf| match super::load_reference(&p, width, height) {
        Ok(img) => Ok(img),
        Err(ImageFileError::Missing { .. }) => Err(EnvelopeError::Missing(p)),
        Err(e) => Err(EnvelopeError::Bad(e)),
    };
    let (lo, hi) = (read(lo_path(reference))?, read(hi_path(reference))?);
    let inverted = lo
        .as_raw()
        .iter()
        .zip(hi.as_raw())
        .filter(|(l, h)| l > h)
        .count() as u64;
    if inverted > 0 {
        return Err(EnvelopeError::Inverted {
            path: lo_path(reference),
            count: inverted,
        });
    }
    Ok(Envelope {
        lo,
        hi,
        silhouette: None,
        background: None,
        widths: None,
    })
}

/// Compares `actual`, drawn with `samples` per pixel, with the envelope
/// (sizes checked here).
pub fn compare(
    params: &EnvelopeParams,
    actual: &RgbaImage,
    env: &Envelope,
    samples: u32,
) -> Comparison {
    let (w, h) = env.lo.dimensions();
    if actual.dimensions() != (w, h) || env.hi.dimensions() != (w, h) {
        let (aw, ah) = actual.dimensions();
        return Comparison {
            passed: false,
            message: format!(
                "envelope: size mismatch: the actual picture is {aw}x{ah}, the envelope {w}x{h}"
            ),
            metrics: BTreeMap::new(),
            diff: RgbaImage::new(aw, ah),
        };
    }
    let (wu, hu) = (w as usize, h as usize);
    let raw = actual.as_raw();
    let mut diff = RgbaImage::from_pixel(w, h, image::Rgba([0, 0, 0, 255]));
    let (mut failing, mut shifted, mut worst) = (0u64, 0u64, 0u8);
    let mut worst_at = (0, 0);
    for y in 0..hu {
        for x in 0..wu {
            let i = y * wu + x;
            let px = &raw[i * 4..i * 4 + 4];
            let e = env.excess(i, px, params.slack);
            if e == 0 {
                continue;
            }
            let near = params.allow_shift
                && (y.saturating_sub(1)..(y + 2).min(hu)).any(|ny| {
                    (x.saturating_sub(1)..(x + 2).min(wu)).any(|nx| {
                        (nx, ny) != (x, y) && env.excess(ny * wu + nx, px, params.slack) == 0
                    })
                });
            if near {
                shifted += 1;
                diff.put_pixel(x as u32, y as u32, image::Rgba([0, 96, 255, 255]));
                continue;
            }
            failing += 1;
            if e > worst {
                worst = e;
                worst_at = (x, y);
            }
            let v = 128u8.saturating_add(e / 2);
            diff.put_pixel(x as u32, y as u32, image::Rgba([v, 0, v / 2, 255]));
        }
    }
    let total = (wu * hu) as f64;
    let max_shifted = (params.max_shifted_fraction * total).floor() as u64;
    let mut metrics = BTreeMap::from([
        ("envelope_failing_pixels".to_owned(), failing as f64),
        ("envelope_shifted_pixels".to_owned(), shifted as f64),
        ("envelope_max_excess".to_owned(), f64::from(worst)),
    ]);
    let mut too_pure = None;
    if let Some((wide, fraction)) = intermediate_fraction(actual, env).filter(|_| samples > 1) {
        metrics.insert("envelope_wide_pixels".to_owned(), wide as f64);
        metrics.insert("envelope_intermediate_fraction".to_owned(), fraction);
        if wide >= MIN_WIDE_PIXELS && fraction < params.min_intermediate_fraction {
            too_pure = Some(format!(
                "envelope: only {:.0} % of {wide} silhouette pixels lie between their bounds (at least {:.0} % at MSAA {samples}): the resolve did not blend the samples",
                fraction * 100.0,
                params.min_intermediate_fraction * 100.0
            ));
        }
    }
    // Recorded from 2 samples, judged from CLEAR_EDGE_MIN_SAMPLES.
    if let Some((edges, fraction)) =
        clear_edge_fraction(actual, env, params.slack).filter(|_| samples > 1)
    {
        metrics.insert("envelope_edge_pixels".to_owned(), edges as f64);
        metrics.insert("envelope_clear_edge_fraction".to_owned(), fraction);
        if too_pure.is_none()
            && samples >= CLEAR_EDGE_MIN_SAMPLES
            && edges >= MIN_EDGE_PIXELS
            && fraction > params.max_clear_edge_fraction
        {
            too_pure = Some(format!(
                "envelope: {:.0} % of {edges} edge pixels (the mesh over a third to two thirds of the pixel) show only the clear colour (at most {:.0} % at MSAA {samples}): the resolve did not blend the samples",
                fraction * 100.0,
                params.max_clear_edge_fraction * 100.0
            ));
        }
    }
    let passed = failing <= params.max_failing_pixels
        && shifted <= max_shifted
        && worst <= params.max_excess
        && too_pure.is_none();
    let message = if let Some(m) = too_pure {
        m
    } else if passed {
        format!(
            "envelope: {failing} pixels outside the envelope (limit {}), {shifted} inside a neighbour's",
            params.max_failing_pixels
        )
    } else {
        format!(
            "envelope: {failing} pixels outside the envelope widened by {} (limit {}), the worst by {worst} (limit {}) at ({}, {}); {shifted} inside only a neighbour's (limit {max_shifted})",
            params.slack, params.max_failing_pixels, params.max_excess, worst_at.0, worst_at.1
        )
    };
    Comparison {
        passed,
        message,
        metrics,
        diff,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid(w: u32, h: u32, c: [u8; 4]) -> RgbaImage {
        RgbaImage::from_pixel(w, h, image::Rgba(c))
    }

    fn params(slack: u8, max_failing: u64) -> EnvelopeParams {
        EnvelopeParams {
            slack,
            max_failing_pixels: max_failing,
            max_excess: u8::MAX,
            allow_shift: true,
            max_shifted_fraction: 0.02,
            min_intermediate_fraction: 0.0,
            max_clear_edge_fraction: 1.0,
            source: None,
        }
    }

    #[test]
    fn inside_the_bounds_passes_outside_fails_by_the_excess() {
        let env = Envelope::of([
            &solid(8, 8, [10, 10, 10, 255]),
            &solid(8, 8, [20, 30, 10, 255]),
        ])
        .unwrap();
        assert_eq!(env.lo.get_pixel(0, 0).0, [10, 10, 10, 255]);
        assert_eq!(env.hi.get_pixel(0, 0).0, [20, 30, 10, 255]);
        assert!(compare(&params(0, 0), &solid(8, 8, [15, 25, 10, 255]), &env, 1).passed);
        let mut a = solid(8, 8, [15, 25, 10, 255]);
        a.put_pixel(3, 3, image::Rgba([15, 25, 40, 255]));
        let c = compare(&params(2, 0), &a, &env, 1);
        assert!(!c.passed, "{}", c.message);
        assert_eq!(c.metrics["envelope_failing_pixels"], 1.0);
        assert_eq!(c.metrics["envelope_max_excess"], 28.0); // 40 - (10 + 2)
        assert!(compare(&params(30, 0), &a, &env, 1).passed);
        assert!(compare(&params(0, 1), &a, &env, 1).passed);
        // One pixel, but far out: the excess limit fails it.
        let mut p = params(0, 1);
        p.max_excess = 16;
        assert!(!compare(&p, &a, &env, 1).passed);
    }

    #[test]
    fn a_silhouette_moved_by_a_pixel_passes_through_the_shift() {
        // Reference: left half dark, right half light; actual: the edge one
        // column to the right.
        let mut r = solid(16, 16, [200, 200, 200, 255]);
        let mut a = r.clone();
        for y in 0..16 {
            for x in 0..8 {
                r.put_pixel(x, y, image::Rgba([0, 0, 0, 255]));
            }
            for x in 0..9 {
                a.put_pixel(x, y, image::Rgba([0, 0, 0, 255]));
            }
        }
        let env = Envelope::of([&r]).unwrap();
        let mut p = params(0, 0);
        p.max_shifted_fraction = 0.1;
        let c = compare(&p, &a, &env, 1);
        assert!(c.passed, "{}", c.message);
        assert_eq!(c.metrics["envelope_shifted_pixels"], 16.0);
        p.allow_shift = false;
        assert!(!compare(&p, &a, &env, 1).passed);
    }

    /// A derived envelope of a 40x40 picture: the clear colour on the left
    /// (x < 19), a mesh of one colour on the right (x > 19), column 19 the
    /// edge, half covered, with the hull of both as its bounds.
    fn edge_envelope() -> Envelope {
        const CLEAR: [u8; 4] = [40, 44, 52, 255];
        const MESH: [u8; 4] = [200, 100, 60, 255];
        let mut env = Envelope::of([&solid(40, 40, CLEAR)]).unwrap();
        let mut background = solid(40, 40, [255, 255, 255, 255]);
        for y in 0..40 {
            for x in 19..40 {
                let grey = if x == 19 { 127 } else { 0 }; // 8 of 16
                background.put_pixel(x, y, image::Rgba([grey, grey, grey, 255]));
                env.hi.put_pixel(x, y, image::Rgba(MESH));
                if x > 19 {
                    env.lo.put_pixel(x, y, image::Rgba(MESH));
                }
            }
        }
        env.background = Some(background);
        env
    }

    #[test]
    fn background_shares_read_back_as_the_counts_written() {
        let mut coverage = solid(4, 4, [40, 44, 52, 255]);
        for n in 0..=16u32 {
            for i in 0..16 {
                let p = if i < n {
                    [40, 44, 52, 255]
                } else {
                    [9, 9, 9, 255]
                };
                coverage.put_pixel(i % 4, i / 4, image::Rgba(p));
            }
            let share =
                crate::gate::envelope_build::background_share(&coverage, 1, 1, [40, 44, 52, 255]);
            assert_eq!(u32::from(background_count(share.get_pixel(0, 0).0[0])), n);
        }
    }

    #[test]
    fn an_edge_left_at_the_clear_colour_fails_from_four_samples() {
        let env = edge_envelope();
        let mut p = params(3, 0);
        p.max_clear_edge_fraction = 0.1;
        // A resolve that blends: the edge column half mesh, half clear.
        let mut blended = env.lo.clone();
        for y in 0..40 {
            blended.put_pixel(19, y, image::Rgba([120, 72, 56, 255]));
        }
        let c = compare(&p, &blended, &env, 4);
        assert!(c.passed, "{}", c.message);
        assert_eq!(c.metrics["envelope_edge_pixels"], 40.0);
        assert_eq!(c.metrics["envelope_clear_edge_fraction"], 0.0);
        // One sample a pixel: the clear colour on 12 of the 40 edge pixels
        // (within the slack of it), the mesh's colour on the rest. Every
        // pixel lies inside its bounds.
        let mut one_sample = blended.clone();
        for y in 0..40 {
            let v = if y < 12 {
                [42, 45, 50, 255]
            } else {
                [200, 100, 60, 255]
            };
            one_sample.put_pixel(19, y, image::Rgba(v));
        }
        let c = compare(&p, &one_sample, &env, 4);
        assert!(!c.passed);
        assert_eq!(c.metrics["envelope_clear_edge_fraction"], 0.3);
        assert!(
            c.message.contains("30 % of 40 edge pixels"),
            "{}",
            c.message
        );
        assert!(
            compare(&params(3, 0), &one_sample, &env, 4).passed,
            "not checked by default"
        );
        // Two samples may both miss a mesh edge along their diagonal: not
        // judged below four.
        assert!(compare(&p, &one_sample, &env, 2).passed);
        // A mesh as dark as the background is not judged: a blend there
        // lies within the slack of the clear colour on any device.
        let mut dark = env.clone();
        for y in 0..40 {
            // The hull reaches 20 levels from the clear colour.
            dark.hi.put_pixel(19, y, image::Rgba([60, 60, 60, 255]));
        }
        let c = compare(&p, &one_sample, &dark, 4);
        assert_eq!(c.metrics["envelope_edge_pixels"], 0.0);
        assert!(c.passed, "{}", c.message);
        // Too few edge pixels say nothing: 12 clear of 30 is not judged.
        let mut few = env.clone();
        let bg = few.background.as_mut().unwrap();
        for y in 12..22 {
            bg.put_pixel(19, y, image::Rgba([0, 0, 0, 255]));
        }
        let c = compare(&p, &one_sample, &few, 4);
        assert_eq!(c.metrics["envelope_edge_pixels"], 30.0);
        assert!(c.passed, "{}", c.message);
    }

    #[test]
    fn a_derived_envelope_without_its_own_background_share_is_refused_naming_it() {
        let dir = std::env::temp_dir().join(format!("vkgate-derived-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let source = solid(8, 8, [40, 44, 52, 255]);
        let source_path = dir.join("msaa-1.png");
        super::super::save_png(&source_path, &source).unwrap();
        // The source's own envelope: the picture itself, no wider.
        for p in [lo_path(&source_path), hi_path(&source_path)] {
            super::super::save_png(&p, &source).unwrap();
        }
        let source_meta = serde_json::json!({
            "reference_digest": super::super::digest(&source),
            LO_DIGEST: super::super::picture_digest(&source),
            HI_DIGEST: super::super::picture_digest(&source),
        });
        std::fs::write(sidecar_path(&source_path), source_meta.to_string()).unwrap();
        let reference = dir.join("msaa-8.png");
        for p in [
            lo_path(&reference),
            hi_path(&reference),
            silhouette_path(&reference),
        ] {
            super::super::save_png(&p, &source).unwrap();
        }
        let background = solid(8, 8, [255, 255, 255, 255]);
        let meta = serde_json::json!({
            "derived": true,
            "sources": { "msaa-1.png": super::super::digest(&source) },
            "background_digest": super::super::digest(&background),
            LO_DIGEST: super::super::picture_digest(&source),
            HI_DIGEST: super::super::picture_digest(&source),
            SILHOUETTE_DIGEST: super::super::picture_digest(&source),
        });
        std::fs::write(sidecar_path(&reference), meta.to_string()).unwrap();
        let err = Envelope::load_derived(&reference, 8, 8).unwrap_err();
        assert!(
            matches!(&err, EnvelopeError::Missing(p) if *p == background_path(&reference)),
            "{err}"
        );
        assert!(err.to_string().contains("msaa-8.background.png"), "{err}");
        // Another share than the one built with the envelope is stale.
        super::super::save_png(&background_path(&reference), &source).unwrap();
        let err = Envelope::load_derived(&reference, 8, 8).unwrap_err();
        assert!(matches!(&err, EnvelopeError::Stale { .. }), "{err}");
        super::super::save_png(&background_path(&reference), &background).unwrap();
        let env = Envelope::load_derived(&reference, 8, 8).unwrap();
        assert!(env.background.is_some() && env.silhouette.is_some());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
