//! What an envelope must satisfy before any picture is judged by it, checked
//! in code on every load so that no file can switch it off: bounds must be
//! explained by the picture they bound. A pull request that touches only
//! binary files (an all-0 `lo`, an all-255 `hi`, and a sidecar rewritten to
//! match) would otherwise pass every fault.
//!
//! - **Containment**: every pixel of the reference lies inside its bounds,
//!   per channel. A derived level (an MSAA level the blessing device lacks)
//!   contains the references it was derived from on its interior pixels.
//! - **Width**: a legal variation of the render (sub-pixel position,
//!   sub-texel coordinate, level of detail) moves what the reference shows
//!   by a few pixels at most, so a pixel's bounds lie within the hull of
//!   the reference's values around it ([`HULL_RADIUS`]), widened by
//!   [`WIDTH_LEVELS`]. Sub-pixel geometry that the reference does not show
//!   at all (a grid box between pixels) can reach further: at most
//!   [`WIDE_INTERIOR_SHARE`] of the pixels may.
//! - **Derived levels** take the union of their sources' bounds, or their
//!   hull over a silhouette pixel's 3x3 neighbourhood: no pixel of one may
//!   reach beyond the hull of the sources' bounds by more than
//!   [`WIDTH_LEVELS`]. The sources' envelopes are checked first, as a run
//!   checks them. The silhouette (the coverage pass's `.silhouette.png`)
//!   may cover at most [`MAX_SILHOUETTE_SHARE`] of the picture and must
//!   hold every pixel that the background share says is partly covered.
//!
//! The constants were measured on every committed envelope (lavapipe
//! 22.3.6, the sweep of `crate::gate::envelope_build`); `vkgate envelope --check`
//! prints the same figures for any references folder:
//!
//! | what | largest measured | where | limit |
//! |---|---|---|---|
//! | pixels beyond the reference's 7x7 hull by more than 16 levels | 0.157 % | mask msaa-1 | 0.25 % |
//! | a derived level's pixels beyond its sources' bounds' 7x7 hull | 0 | every one | 0 |
//! | silhouette pixels of the picture | 14.6 % | mask msaa-2 | 25 % |
//!
//! With a 5x5 hull the share reached 1.17 % (the magnified box texture
//! moves its edges by more than two pixels under a LOD bias), and with
//! 8 levels 3.8 % of the grid's pixels reached beyond it: hence 7x7 and
//! 16 levels. Where the reference shows nothing that explains them
//! (sub-pixel boxes of the bench grid, a thin Cornell-box edge), a few
//! pixels reach up to 166 levels beyond it: the share, not the distance,
//! is limited. An all-0/all-255 envelope puts nearly every pixel beyond
//! the hull.

use image::RgbaImage;

/// How far (pixels) the hull of the reference's values reaches around a
/// pixel: the legal variations move a magnified texture's edges by up to
/// about three pixels.
pub const HULL_RADIUS: u32 = 3;

/// How far (levels) a pixel's bounds may reach beyond that hull before the
/// pixel counts as *wide*.
pub const WIDTH_LEVELS: u8 = 16;

/// The largest share of a blessed envelope's pixels that may be wide.
pub const WIDE_INTERIOR_SHARE: f64 = 0.0025;

/// The largest share of a picture a derived envelope's silhouette may
/// cover.
pub const MAX_SILHOUETTE_SHARE: f64 = 0.25;

/// Why an envelope's bounds are not explained by what they bound: a
/// sentence that names the check.
#[derive(Clone, Debug, PartialEq)]
pub enum Unexplained {
    /// Containment: `count` pixels of a reference outside the bounds, the
    /// first at `at`.
    Uncontained { count: u64, at: (u32, u32) },
    /// Width: too many pixels, or too far, beyond the reference's hull.
    TooWide(String),
    /// The silhouette file does not fit the picture.
    Silhouette(String),
}

impl std::fmt::Display for Unexplained {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unexplained::Uncontained { count, at } => write!(
                f,
                "containment: {count} pixels of the reference lie outside the bounds, the first at ({}, {}); bounds must contain the picture they bound",
                at.0, at.1
            ),
            Unexplained::TooWide(why) => write!(f, "width: {why}"),
            Unexplained::Silhouette(why) => write!(f, "silhouette: {why}"),
        }
    }
}

/// What the width check measured, for `vkgate envelope --check`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Widths {
    pub pixels: u64,
    pub silhouette_pixels: u64,
    /// Non-silhouette pixels beyond the hull by more than [`WIDTH_LEVELS`].
    pub wide_interior: u64,
    /// Silhouette pixels beyond it by more than [`WIDTH_LEVELS`].
    pub wide_silhouette: u64,
    /// The furthest any silhouette pixel reaches beyond the hull.
    pub silhouette_excess: u8,
    /// The furthest any other pixel does (not limited: see the module).
    pub interior_excess: u8,
}

/// `part` of `of` as a fraction, 0 of nothing.
fn share(part: u64, of: u64) -> f64 {
    if of == 0 {
        0.0
    } else {
        part as f64 / of as f64
    }
}

/// The first pixel, and how many, where `picture` lies outside `lo..=hi`
/// in some channel, among the pixels `judged` keeps.
pub fn uncontained(
    lo: &RgbaImage,
    hi: &RgbaImage,
    picture: &RgbaImage,
    judged: impl Fn(usize) -> bool,
) -> Option<Unexplained> {
    let (w, _) = lo.dimensions();
    let (lo, hi, px) = (lo.as_raw(), hi.as_raw(), picture.as_raw());
    let mut count = 0u64;
    let mut first = None;
    for (i, ((l, h), p)) in lo
        .chunks_exact(4)
        .zip(hi.chunks_exact(4))
        .zip(px.chunks_exact(4))
        .enumerate()
    {
        if !judged(i) || (0..4).all(|c| l[c] <= p[c] && p[c] <= h[c]) {
            continue;
        }
        count += 1;
        first.get_or_insert(((i as u32) % w, (i as u32) / w));
    }
    first.map(|at| Unexplained::Uncontained { count, at })
}

/// Per pixel and channel, the least and the greatest value any of
/// `pictures` (one size, at least one) holds within `radius` pixels: two
/// separable passes of a min and a max over shifted rows, once per
/// envelope a worker loads (about 50 ms for 256x256 in a debug build).
pub fn hull(pictures: &[&RgbaImage], radius: u32) -> (Vec<u8>, Vec<u8>) {
    let (w, h) = pictures[0].dimensions();
    let (row, h, r) = (w as usize * 4, h as usize, radius as usize);
    let mut lo = pictures[0].as_raw().clone();
    let mut hi = lo.clone();
    for p in &pictures[1..] {
        for ((l, u), v) in lo.iter_mut().zip(hi.iter_mut()).zip(p.as_raw()) {
            *l = (*l).min(*v);
            *u = (*u).max(*v);
        }
    }
    let spread = |src: &[u8], keep: fn(u8, u8) -> u8| -> Vec<u8> {
        // Along each row: every pixel takes its neighbours up to r away.
        let mut across = src.to_vec();
        for (out, src) in across.chunks_exact_mut(row).zip(src.chunks_exact(row)) {
            for k in 1..=r.min(row / 4) {
                let shift = 4 * k;
                for (o, v) in out[..row - shift].iter_mut().zip(&src[shift..]) {
                    *o = keep(*o, *v);
                }
                for (o, v) in out[shift..].iter_mut().zip(&src[..row - shift]) {
                    *o = keep(*o, *v);
                }
            }
        }
        // Down each column: every row takes the rows up to r away.
        let mut out = across.clone();
        for y in 0..h {
            let target = &mut out[y * row..(y + 1) * row];
            for ny in y.saturating_sub(r)..(y + r + 1).min(h) {
                if ny == y {
                    continue;
                }
                for (o, v) in target.iter_mut().zip(&across[ny * row..(ny + 1) * row]) {
                    *o = keep(*o, *v);
                }
            }
        }
        out
    };
    (spread(&lo, u8::min), spread(&hi, u8::max))
}

/// Measures how far `lo`/`hi` reach beyond the hull of `references` (the
/// reference, or a derived level's sources), with `silhouette` (a derived
/// level's silhouette pixels) judged apart.
pub fn widths(
    lo: &RgbaImage,
    hi: &RgbaImage,
    references: &[&RgbaImage],
    silhouette: Option<&[bool]>,
) -> Widths {
    let (hull_lo, hull_hi) = hull(references, HULL_RADIUS);
    let mut out = Widths {
        pixels: u64::from(lo.width()) * u64::from(lo.height()),
        ..Widths::default()
    };
    for (i, ((l, u), (hl, hu))) in lo
        .as_raw()
        .chunks_exact(4)
        .zip(hi.as_raw().chunks_exact(4))
        .zip(hull_lo.chunks_exact(4).zip(hull_hi.chunks_exact(4)))
        .enumerate()
    {
        let excess = (0..4)
            .map(|c| hl[c].saturating_sub(l[c]).max(u[c].saturating_sub(hu[c])))
            .max()
            .unwrap_or(0);
        let on_silhouette = silhouette.is_some_and(|s| s.get(i) == Some(&true));
        if on_silhouette {
            out.silhouette_pixels += 1;
            out.wide_silhouette += u64::from(excess > WIDTH_LEVELS);
            out.silhouette_excess = out.silhouette_excess.max(excess);
        } else {
            out.wide_interior += u64::from(excess > WIDTH_LEVELS);
            out.interior_excess = out.interior_excess.max(excess);
        }
    }
    out
}

impl Widths {
    /// Whether a blessed envelope's widths are within the stated limits.
    pub fn judge(&self) -> Result<(), Unexplained> {
        let wide = self.wide_interior + self.wide_silhouette;
        if share(wide, self.pixels) > WIDE_INTERIOR_SHARE {
            return Err(Unexplained::TooWide(format!(
                "{:.2} % of the pixels ({wide}) reach more than {WIDTH_LEVELS} levels beyond the reference's values within {HULL_RADIUS} pixels (at most {:.2} %): bounds wider than the legal variations explain",
                share(wide, self.pixels) * 100.0,
                WIDE_INTERIOR_SHARE * 100.0
            )));
        }
        Ok(())
    }

    /// Whether a derived envelope, measured against its sources' bounds,
    /// is what the derivation makes.
    pub fn judge_derived(&self) -> Result<(), Unexplained> {
        if share(self.silhouette_pixels, self.pixels) > MAX_SILHOUETTE_SHARE {
            return Err(Unexplained::Silhouette(format!(
                "it covers {:.1} % of the picture (at most {:.0} %)",
                share(self.silhouette_pixels, self.pixels) * 100.0,
                MAX_SILHOUETTE_SHARE * 100.0
            )));
        }
        let wide = self.wide_interior + self.wide_silhouette;
        if wide > 0 {
            return Err(Unexplained::TooWide(format!(
                "{wide} pixels reach more than {WIDTH_LEVELS} levels beyond the bounds of the levels it was derived from within {HULL_RADIUS} pixels, the furthest by {} levels (none may: a derived level takes the union of its sources' bounds, or their hull around a silhouette)",
                self.silhouette_excess.max(self.interior_excess)
            )));
        }
        Ok(())
    }
}

/// How many of 16 sub-pixels a grey level of `msaa-N.background.png`
/// stands for (written by [`crate::gate::envelope_build::background_share`]).
pub fn background_count(grey: u8) -> u8 {
    ((u32::from(grey) * 16 + 127) / 255) as u8
}

/// A derived level's silhouette must hold every pixel that its background
/// share says is partly covered: the coverage pass marks each such pixel,
/// where the mesh meets the clear colour.
pub fn silhouette_holds_the_edges(
    silhouette: &[bool],
    background: &RgbaImage,
) -> Result<(), Unexplained> {
    let (w, _) = background.dimensions();
    let missing: Vec<usize> = background
        .pixels()
        .enumerate()
        .filter(|(i, p)| {
            let n = background_count(p.0[0]);
            (1..16).contains(&n) && silhouette.get(*i) != Some(&true)
        })
        .map(|(i, _)| i)
        .collect();
    match missing.first() {
        None => Ok(()),
        Some(&i) => Err(Unexplained::Silhouette(format!(
            "{} pixels that the background share says are partly covered are not on it, the first at ({}, {})",
            missing.len(),
            i as u32 % w,
            i as u32 / w
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid(w: u32, h: u32, c: [u8; 4]) -> RgbaImage {
        RgbaImage::from_pixel(w, h, image::Rgba(c))
    }

    #[test]
    fn the_hull_spans_the_neighbourhood_and_no_further() {
        let mut r = solid(16, 16, [10, 10, 10, 255]);
        r.put_pixel(8, 8, image::Rgba([200, 10, 10, 255]));
        let (lo, hi) = hull(&[&r], 3);
        let at = |x: usize, y: usize| (lo[(y * 16 + x) * 4], hi[(y * 16 + x) * 4]);
        assert_eq!(at(5, 5), (10, 200));
        assert_eq!(at(11, 11), (10, 200));
        assert_eq!(at(4, 8), (10, 10));
        assert_eq!(at(8, 12), (10, 10));
    }

    #[test]
    fn bounds_of_all_0_and_all_255_are_too_wide() {
        let r = solid(64, 64, [90, 120, 60, 255]);
        let w = widths(
            &solid(64, 64, [0; 4]),
            &solid(64, 64, [255; 4]),
            &[&r],
            None,
        );
        assert_eq!(w.wide_interior, 64 * 64);
        let e = w.judge().unwrap_err();
        assert!(
            e.to_string().starts_with("width: 100.00 % of the pixels"),
            "{e}"
        );
    }

    #[test]
    fn bounds_within_the_levels_pass_and_a_few_wide_pixels_are_allowed() {
        let r = solid(100, 100, [90, 120, 60, 255]);
        let (mut lo, mut hi) = (
            solid(100, 100, [74, 104, 44, 255]),
            solid(100, 100, [106, 136, 76, 255]),
        );
        assert_eq!(widths(&lo, &hi, &[&r], None).judge(), Ok(()));
        // 25 of 10,000 pixels (0.25 %) may be wide; the 26th is one too many.
        for i in 0..26 {
            hi.put_pixel(i, 0, image::Rgba([255, 255, 255, 255]));
        }
        let w = widths(&lo, &hi, &[&r], None);
        assert_eq!(w.wide_interior, 26);
        assert!(w.judge().is_err());
        hi.put_pixel(0, 0, image::Rgba([106, 136, 76, 255]));
        assert_eq!(widths(&lo, &hi, &[&r], None).judge(), Ok(()));
        lo.put_pixel(50, 50, image::Rgba([0, 0, 0, 255]));
        assert!(widths(&lo, &hi, &[&r], None).judge().is_err());
    }

    #[test]
    fn a_derived_level_may_not_reach_beyond_its_sources_bounds() {
        let source = solid(100, 100, [90, 90, 90, 255]);
        let mut hi = source.clone();
        let sil: Vec<bool> = (0..100 * 100).map(|i| i < 100).collect();
        let w = widths(&source, &hi, &[&source], Some(&sil));
        assert_eq!((w.silhouette_pixels, w.wide_silhouette), (100, 0));
        assert_eq!(w.judge_derived(), Ok(()));
        hi.put_pixel(3, 0, image::Rgba([90 + 17, 90, 90, 255]));
        let e = widths(&source, &hi, &[&source], Some(&sil))
            .judge_derived()
            .unwrap_err();
        assert!(e.to_string().contains("1 pixels reach more than 16 levels beyond the bounds of the levels it was derived from"), "{e}");
        // A silhouette over the whole picture is not a silhouette.
        let e = widths(&source, &source, &[&source], Some(&vec![true; 100 * 100]))
            .judge_derived()
            .unwrap_err();
        assert!(matches!(e, Unexplained::Silhouette(_)), "{e}");
    }

    #[test]
    fn a_bound_that_excludes_the_references_own_pixel_is_uncontained() {
        let r = solid(8, 8, [50, 50, 50, 255]);
        let (lo, mut hi) = (r.clone(), r.clone());
        assert_eq!(uncontained(&lo, &hi, &r, |_| true), None);
        hi.put_pixel(5, 2, image::Rgba([50, 49, 50, 255]));
        hi.put_pixel(6, 2, image::Rgba([50, 49, 50, 255]));
        let e = uncontained(&lo, &hi, &r, |_| true).unwrap();
        assert_eq!(
            e,
            Unexplained::Uncontained {
                count: 2,
                at: (5, 2)
            }
        );
        assert!(e.to_string().starts_with("containment: 2 pixels"), "{e}");
        // Pixels left out (a derived level's silhouette) are not judged.
        assert_eq!(uncontained(&lo, &hi, &r, |i| i / 8 != 2), None);
    }

    #[test]
    fn a_partly_covered_pixel_must_be_on_the_silhouette() {
        let mut bg = solid(4, 1, [0, 0, 0, 255]);
        bg.put_pixel(1, 0, image::Rgba([127, 127, 127, 255]));
        bg.put_pixel(3, 0, image::Rgba([255, 255, 255, 255]));
        assert_eq!(
            silhouette_holds_the_edges(&[false, true, false, false], &bg),
            Ok(())
        );
        let e = silhouette_holds_the_edges(&[false; 4], &bg).unwrap_err();
        assert!(e.to_string().contains("first at (1, 0)"), "{e}");
    }
}
