//! `flip`: NVIDIA's FLIP perceptual difference through `nv-flip`.
//!
//! LDR FLIP on the sRGB RGB channels (alpha dropped: FLIP models what a
//! person sees) at the crate's default of 67 pixels per degree (a 0.7 m
//! viewing distance from a 24" 4K monitor). The error map (0..=1 a pixel)
//! goes through the crate's pool for the mean and the percentile; the
//! percentile is the nearest-rank one over pixels (unweighted), so
//! `flip_p99 <= 0.3` reads "99 % of pixels have an error of at most 0.3". The
//! diff is the error map through FLIP's magma colour map, as the FLIP tool
//! shows it.

use std::collections::BTreeMap;

use image::RgbaImage;
use nv_flip::{FlipImageRgb8, FlipPool, DEFAULT_PIXELS_PER_DEGREE};

use super::heat::marked_everywhere;
use super::{format_worst, Comparison, FlipParams, TopK};

/// Sizes must already match (checked by [`super::compare`]).
pub(super) fn compare(
    params: &FlipParams,
    actual: &RgbaImage,
    reference: &RgbaImage,
) -> Comparison {
    let (w, h) = reference.dimensions();
    let p = params.percentile;
    let p_name = percentile_metric(p);
    if !(0.0..=1.0).contains(&p)
        || !params.max_mean.is_finite()
        || !params.max_at_percentile.is_finite()
    {
        return Comparison {
            passed: false,
            message: format!(
                "flip: invalid limits (max_mean {}, max_at_percentile {}, percentile {p}; the percentile must be within 0..=1)",
                params.max_mean, params.max_at_percentile
            ),
            metrics: BTreeMap::new(),
            diff: marked_everywhere(w, h),
        };
    }
    if w == 0 || h == 0 {
        return Comparison {
            passed: true,
            message: "flip: empty picture".to_owned(),
            metrics: BTreeMap::from([
                ("flip_mean".to_owned(), 0.0),
                (p_name, 0.0),
                ("flip_max".to_owned(), 0.0),
            ]),
            diff: RgbaImage::new(w, h),
        };
    }

    // nv-flip sizes its buffers as `width * height * 3` in u32 and panics on
    // overflow; refuse such a picture instead.
    if u64::from(w) * u64::from(h) * 3 > u64::from(u32::MAX) {
        return Comparison {
            passed: false,
            message: format!("flip: {w}x{h} is too large for nv-flip"),
            metrics: BTreeMap::new(),
            diff: marked_everywhere(w, h),
        };
    }
    let error_map = nv_flip::flip(
        flip_image(reference),
        flip_image(actual),
        DEFAULT_PIXELS_PER_DEGREE,
    );
    let mut pool = FlipPool::from_image(&error_map);
    let mean = pool.mean();
    let at_percentile = pool.get_percentile(p, false);
    // The pool's maximum starts at FLT_MIN, not 0, so identical pictures
    // would report 1e-38: take the maximum from the map itself.
    let errors = error_map.to_vec();
    let max = errors.iter().copied().fold(0.0f32, f32::max);

    let mean_ok = mean <= params.max_mean;
    let percentile_ok = at_percentile <= params.max_at_percentile;
    let passed = mean_ok && percentile_ok;

    let label = &p_name["flip_".len()..];
    let mut message = format!(
        "flip: mean {mean:.4} ({} {}), {label} {at_percentile:.4} ({} {}), max {max:.4}",
        if mean_ok { "limit" } else { "over the limit" },
        params.max_mean,
        if percentile_ok {
            "limit"
        } else {
            "over the limit"
        },
        params.max_at_percentile,
    );
    if !passed {
        let mut worst = TopK::<3, f32>::new();
        for (i, &e) in errors.iter().enumerate() {
            if e > 0.0 {
                worst.offer(e, i);
            }
        }
        let worst = worst.into_vec();
        if !worst.is_empty() {
            message.push_str("; worst ");
            message.push_str(&format_worst(&worst, w, "error", |e| format!("{e:.3}")));
        }
    }

    let magma = error_map.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    let raw: Vec<u8> = magma
        .chunks_exact(3)
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect();
    let diff = RgbaImage::from_raw(w, h, raw).unwrap_or_else(|| marked_everywhere(w, h));

    Comparison {
        passed,
        message,
        metrics: BTreeMap::from([
            ("flip_mean".to_owned(), f64::from(mean)),
            (p_name, f64::from(at_percentile)),
            ("flip_max".to_owned(), f64::from(max)),
        ]),
        diff,
    }
}

/// The metric name of a percentile: 0.99 → `flip_p99`, 0.995 → `flip_p99_5`.
fn percentile_metric(p: f32) -> String {
    let pct = f64::from(p) * 100.0;
    let rounded = pct.round();
    if (pct - rounded).abs() < 1e-4 {
        format!("flip_p{rounded:.0}")
    } else {
        let s = format!("{pct:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        format!("flip_p{}", s.replace('.', "_"))
    }
}

/// FLIP's own image type, RGB only.
fn flip_image(image: &RgbaImage) -> FlipImageRgb8 {
    let rgb: Vec<u8> = image
        .as_raw()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    FlipImageRgb8::with_data(image.width(), image.height(), &rgb)
}

#[cfg(test)]
mod tests {
    use super::super::test_images::*;
    use super::super::{compare, FlipParams, Method};
    use super::percentile_metric;

    fn flip(max_mean: f32, max_at_percentile: f32) -> Method {
        Method::Flip(FlipParams {
            max_mean,
            max_at_percentile,
            percentile: 0.99,
        })
    }

    #[test]
    fn identical_pictures_have_zero_error() {
        let a = scene(48, 40);
        let c = compare(&flip(0.0, 0.0), &a, &a);
        assert!(c.passed, "{}", c.message);
        assert_eq!(c.metrics["flip_mean"], 0.0);
        assert_eq!(c.metrics["flip_p99"], 0.0);
        assert_eq!(c.metrics["flip_max"], 0.0);
        assert_eq!(c.diff.dimensions(), (48, 40));
    }

    #[test]
    fn a_large_change_fails_the_mean_and_the_percentile() {
        let reference = scene(48, 40);
        let mut actual = reference.clone();
        for y in 0..40 {
            for x in 0..24 {
                actual.put_pixel(x, y, image::Rgba([255, 255, 0, 255]));
            }
        }
        let c = compare(&flip(0.05, 0.3), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert!(c.metrics["flip_mean"] > 0.05, "{}", c.message);
        assert!(c.metrics["flip_p99"] > 0.3, "{}", c.message);
        assert!(c.message.contains("over the limit 0.05"), "{}", c.message);
        assert!(c.message.contains("worst error="), "{}", c.message);
        // The changed half is bright in the magma map, the other half dark.
        let bright = |x, y| {
            c.diff.get_pixel(x, y).0[..3]
                .iter()
                .map(|&v| u32::from(v))
                .sum::<u32>()
        };
        assert!(bright(10, 20) > bright(45, 20) + 100);
    }

    #[test]
    fn a_small_local_change_fails_only_the_percentile() {
        let reference = solid(64, 64, [128, 128, 128, 255]);
        let mut actual = reference.clone();
        for y in 10..14 {
            for x in 10..14 {
                actual.put_pixel(x, y, image::Rgba([0, 0, 0, 255]));
            }
        }
        // 16 of 4096 pixels changed: a small mean, a large p99.9.
        let method = Method::Flip(FlipParams {
            max_mean: 0.05,
            max_at_percentile: 0.2,
            percentile: 0.999,
        });
        let c = compare(&method, &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert!(c.metrics["flip_mean"] <= 0.05, "{}", c.message);
        assert!(c.metrics["flip_p99_9"] > 0.2, "{}", c.message);
    }

    #[test]
    fn percentile_names_are_stable() {
        assert_eq!(percentile_metric(0.99), "flip_p99");
        assert_eq!(percentile_metric(0.5), "flip_p50");
        assert_eq!(percentile_metric(0.995), "flip_p99_5");
        assert_eq!(percentile_metric(1.0), "flip_p100");
    }

    #[test]
    fn an_invalid_percentile_fails_with_a_message() {
        let a = scene(8, 8);
        let method = Method::Flip(FlipParams {
            max_mean: 0.1,
            max_at_percentile: 0.1,
            percentile: 1.5,
        });
        let c = compare(&method, &a, &a);
        assert!(!c.passed);
        assert!(c.message.contains("percentile 1.5"), "{}", c.message);
    }
}
