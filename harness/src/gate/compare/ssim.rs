//! `ssim`: structural similarity through `image-compare`.
//!
//! We use `image_compare::rgb_similarity_structure` with
//! `Algorithm::MSSIMSimple`: SSIM over 8x8 windows on each of R, G and B
//! (sRGB-encoded, as stored), the score being the lowest of the three
//! channels' mean SSIM. Why this one:
//!
//! - grey SSIM (`gray_similarity_structure` on luma, ~41 ms at 1920x1080 by
//!   measured on a 2-core Debian 12 machine) is blind to a change of hue at equal luma, the kind of bug a
//!   wrong swizzle or colour conversion produces;
//! - `rgb_hybrid_compare` (SSIM on luma plus RMS on chroma) looks like the
//!   cheap fix but is just as blind in practice: it combines the chroma
//!   similarities as `min(1, sqrt(u² + v²))`, which is 1 unless both U and V
//!   are far off (a red turned green of equal luma scores 1.0000; the test
//!   `a_hue_change_at_equal_luma_is_seen` guards this);
//! - `rgba_hybrid_compare` divides similarity by mean alpha, so a picture
//!   whose alpha is 0 somewhere (a cleared background) would be judged
//!   perfect there whatever its colour.
//!
//! The price is three SSIM passes (~130–150 ms at 1920x1080, measured on a 2-core Debian 12 machine),
//! still an order of magnitude below FLIP. Alpha is not compared: SSIM
//! judges what a person sees; `exact` and `threshold` check alpha.
//!
//! The score (`ssim` metric) is 1.0 for identical pictures, lower for less
//! similar ones (SSIM can go below 0 for inverted structure). Calibrate
//! `min_score` against this implementation, not textbook SSIM: image-compare
//! 0.5 sums the (co)variances over a window instead of averaging them (so
//! the stabilising constant C2 weighs 64x less than in the paper and
//! low-contrast changes score much lower) and uses plain 8x8 tiles, not a
//! Gaussian window.
//!
//! The crate's map gives each pixel's per-channel SSIM; the message names
//! the worst 8x8 regions (the SSIM windows) and the diff paints one minus
//! the worst channel's SSIM through the heat ramp.

use std::collections::BTreeMap;

use image::{RgbImage, RgbaImage};

use super::heat::{from_levels, marked_everywhere};
use super::{Comparison, SsimParams, TopK};

/// The SSIM window of `image-compare`, used for the worst-region report.
const WINDOW: u32 = 8;

/// Sizes must already match (checked by [`super::compare`]).
pub(super) fn compare(
    params: &SsimParams,
    actual: &RgbaImage,
    reference: &RgbaImage,
) -> Comparison {
    let (w, h) = reference.dimensions();
    let min = params.min_score;
    if !min.is_finite() {
        return failed(
            w,
            h,
            format!("ssim: min_score {min} is not a number (check the manifest)"),
        );
    }
    if w == 0 || h == 0 {
        return Comparison {
            passed: true,
            message: "ssim: empty picture".to_owned(),
            metrics: BTreeMap::from([("ssim".to_owned(), 1.0)]),
            diff: RgbaImage::new(w, h),
        };
    }
    let similarity = match image_compare::rgb_similarity_structure(
        &image_compare::Algorithm::MSSIMSimple,
        &rgb(reference),
        &rgb(actual),
    ) {
        Ok(s) => s,
        Err(e) => return failed(w, h, format!("ssim: image-compare failed: {e}")),
    };
    let score = similarity.score;
    // The crate's map type is not nameable from outside; its colour map is
    // the same values quantised to 8 bits, precise enough for a picture and
    // for ranking regions.
    let map = similarity.image.to_color_map().to_rgb8();
    let dissimilarity = if map.dimensions() == (w, h) {
        per_pixel_dissimilarity(map.as_raw())
    } else {
        vec![1.0; w as usize * h as usize]
    };
    let worst = worst_regions(&dissimilarity, w, h);
    let passed = score >= min;

    let mut message = format!(
        "ssim: score {score:.4} ({} {min})",
        if passed {
            "limit ≥"
        } else {
            "below the limit"
        }
    );
    if !worst.is_empty() && !passed {
        message.push_str("; worst 8x8 regions ");
        let regions: Vec<String> = worst
            .iter()
            .map(|&(mean, index)| {
                let tiles_x = w.div_ceil(WINDOW) as usize;
                let (tx, ty) = ((index % tiles_x) as u32, (index / tiles_x) as u32);
                let (x0, y0) = (tx * WINDOW, ty * WINDOW);
                let (x1, y1) = ((x0 + WINDOW).min(w) - 1, (y0 + WINDOW).min(h) - 1);
                format!("({x0},{y0})-({x1},{y1}) (SSIM {:.3})", 1.0 - mean)
            })
            .collect();
        message.push_str(&regions.join(", "));
    }
    let levels: Vec<u8> = dissimilarity
        .iter()
        .map(|&d| (d.clamp(0.0, 1.0) * 255.0).round() as u8)
        .collect();
    Comparison {
        passed,
        message,
        metrics: BTreeMap::from([("ssim".to_owned(), score)]),
        diff: from_levels(w, h, &levels),
    }
}

fn failed(w: u32, h: u32, message: String) -> Comparison {
    Comparison {
        passed: false,
        message,
        metrics: BTreeMap::new(),
        diff: marked_everywhere(w, h),
    }
}

/// Drops alpha: SSIM judges what a person sees.
fn rgb(image: &RgbaImage) -> RgbImage {
    let raw: Vec<u8> = image
        .as_raw()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    RgbImage::from_raw(image.width(), image.height(), raw)
        .unwrap_or_else(|| RgbImage::new(image.width(), image.height()))
}

/// The crate's colour map holds each channel's SSIM a pixel, clamped to
/// 0..=1 and scaled to 0..=255. This returns one minus the worst channel's,
/// so that the worst regions are the ones that lower the score most.
fn per_pixel_dissimilarity(map: &[u8]) -> Vec<f32> {
    map.chunks_exact(3)
        .map(|p| 1.0 - f32::from(p[0].min(p[1]).min(p[2])) / 255.0)
        .collect()
}

/// The three 8x8 tiles of highest mean dissimilarity: (mean, tile index).
fn worst_regions(dissimilarity: &[f32], w: u32, h: u32) -> Vec<(f32, usize)> {
    let tiles_x = w.div_ceil(WINDOW) as usize;
    let tiles_y = h.div_ceil(WINDOW) as usize;
    let mut sums = vec![(0f32, 0u32); tiles_x * tiles_y];
    for (i, &d) in dissimilarity.iter().enumerate() {
        let (x, y) = (i % w as usize, i / w as usize);
        let tile = (y / WINDOW as usize) * tiles_x + x / WINDOW as usize;
        if let Some(s) = sums.get_mut(tile) {
            s.0 += d;
            s.1 += 1;
        }
    }
    let mut top = TopK::<3, f32>::new();
    for (tile, &(sum, count)) in sums.iter().enumerate() {
        let mean = sum / count.max(1) as f32;
        if mean > 0.0 {
            top.offer(mean, tile);
        }
    }
    top.into_vec()
}

#[cfg(test)]
mod tests {
    use super::super::test_images::*;
    use super::super::{compare, Method, SsimParams};
    use image::RgbaImage;

    fn ssim(min_score: f64) -> Method {
        Method::Ssim(SsimParams { min_score })
    }

    fn box_blur(image: &RgbaImage, radius: i64) -> RgbaImage {
        let (w, h) = (image.width() as i64, image.height() as i64);
        RgbaImage::from_fn(image.width(), image.height(), |x, y| {
            let mut sum = [0u32; 4];
            let mut n = 0;
            for dy in -radius..=radius {
                for dx in -radius..=radius {
                    let (sx, sy) = (x as i64 + dx, y as i64 + dy);
                    if (0..w).contains(&sx) && (0..h).contains(&sy) {
                        let p = image.get_pixel(sx as u32, sy as u32);
                        for (s, &v) in sum.iter_mut().zip(&p.0) {
                            *s += u32::from(v);
                        }
                        n += 1;
                    }
                }
            }
            image::Rgba(sum.map(|s| (s / n) as u8))
        })
    }

    #[test]
    fn identical_pictures_score_one() {
        let a = scene(64, 48);
        let c = compare(&ssim(0.99), &a, &a);
        assert!(c.passed, "{}", c.message);
        assert!(
            (c.metrics["ssim"] - 1.0).abs() < 1e-9,
            "{}",
            c.metrics["ssim"]
        );
        assert!(c.diff.pixels().all(|p| p.0 == [0, 0, 0, 255]));
    }

    #[test]
    fn heavy_blur_scores_low_and_names_regions() {
        let reference = scene(64, 48);
        let actual = box_blur(&reference, 3);
        let c = compare(&ssim(0.9), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert!(c.metrics["ssim"] < 0.9, "{}", c.message);
        assert!(c.message.contains("worst 8x8 regions ("), "{}", c.message);
    }

    #[test]
    fn heavy_noise_scores_low() {
        let reference = scene(64, 48);
        let mut actual = reference.clone();
        let mut noise = Noise::new(9);
        for p in actual.pixels_mut() {
            for c in &mut p.0[..3] {
                *c = c.saturating_add(noise.next_u8() / 2);
            }
        }
        let c = compare(&ssim(0.8), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert!(c.metrics["ssim"] < 0.8, "{}", c.message);
    }

    #[test]
    fn a_hue_change_at_equal_luma_is_seen() {
        // Grey SSIM would miss this: same luma, different chroma.
        let reference = solid(32, 32, [200, 60, 60, 255]);
        let y = |p: [u8; 4]| {
            0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2])
        };
        let actual_colour = [60u8, 131, 60, 255];
        assert!((y(actual_colour) - y([200, 60, 60, 255])).abs() < 1.0);
        let actual = solid(32, 32, actual_colour);
        let c = compare(&ssim(0.95), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
    }

    #[test]
    fn worst_region_is_where_the_change_is() {
        let reference = scene(64, 64);
        let mut actual = reference.clone();
        for y in 40..48 {
            for x in 8..16 {
                actual.put_pixel(x, y, image::Rgba([255, 255, 255, 255]));
            }
        }
        let c = compare(&ssim(0.999), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert!(
            c.message.contains("worst 8x8 regions (8,40)-(15,47)"),
            "{}",
            c.message
        );
    }

    #[test]
    fn a_nan_limit_fails_with_a_message() {
        let a = scene(8, 8);
        let c = compare(&ssim(f64::NAN), &a, &a);
        assert!(!c.passed);
        assert!(c.message.contains("min_score"), "{}", c.message);
    }
}
