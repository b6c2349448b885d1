//! `threshold`: a per-channel absolute threshold with a 1-pixel position
//! tolerance, checked in both directions.
//!
//! # Semantics
//!
//! A pixel position *matches directly* when every channel (R, G, B and A) of
//! the actual and the reference pixel there differs by at most `channel`.
//!
//! Without `allow_shift`, every position that does not match directly is
//! *failing*.
//!
//! With `allow_shift` (the Vulkan CTS's position-deviation compare), a
//! position that does not match directly is looked at both ways:
//!
//! - *forward*: the actual pixel matches (within `channel`) some reference
//!   pixel in the 3x3 neighbourhood of the position;
//! - *backward*: the reference pixel matches some actual pixel in the 3x3
//!   neighbourhood of the position.
//!
//! If both hold the position is *shifted* (it matched only through a 1-pixel
//! shift); otherwise it is *failing*. The CTS checks only the forward
//! direction, which lets a 1-pixel-wide line that is in the reference but
//! missing from the actual pass (each background pixel of the actual finds
//! background next to the line in the reference). The backward check
//! catches that (`missing_pixels`: reference pixels with no match nearby in
//! the actual) and the forward check catches an extra line
//! (`extra_pixels`: actual pixels with no match nearby in the reference);
//! one position may count in both.
//!
//! The verdict passes when at most `max_failing_pixels` positions fail and at
//! most `max_shifted_fraction` of all pixels are shifted: a few shifted
//! pixels along a silhouette are rasterisation differences between drivers,
//! a picture where most pixels are shifted has moved.
//!
//! # Cost
//!
//! One pass over the raw bytes computes each pixel's largest channel
//! difference; only positions that fail it look at their neighbours (at most
//! 16 neighbour compares each), so the common case costs one streaming pass
//! and even a whole-image shift stays linear.

use std::collections::BTreeMap;

use image::RgbaImage;

use super::heat::{pixel_delta, ramp_table};
use super::{format_worst, Comparison, ThresholdParams, TopK};

/// Sizes must already match (checked by [`super::compare`]).
pub(super) fn compare(
    params: &ThresholdParams,
    actual: &RgbaImage,
    reference: &RgbaImage,
) -> Comparison {
    let (w, h) = reference.dimensions();
    let fraction = params.max_shifted_fraction;
    if !(0.0..=1.0).contains(&fraction) {
        return Comparison {
            passed: false,
            message: format!(
                "threshold: max_shifted_fraction {fraction} is outside 0..=1 (check the manifest)"
            ),
            metrics: BTreeMap::new(),
            diff: super::heat::marked_everywhere(w, h),
        };
    }
    let counts = count(params, actual, reference);
    let n = u64::from(w) * u64::from(h);
    let t = params.channel;
    // shifted > fraction * n  <=>  shifted > floor(fraction * n)
    let shifted_limit = (fraction * n as f64).floor() as u64;
    let failing_ok = counts.failing <= params.max_failing_pixels;
    let shifted_ok = counts.shifted <= shifted_limit;
    let passed = failing_ok && shifted_ok;

    let mut metrics = BTreeMap::from([
        ("over_threshold_pixels".to_owned(), counts.over as f64),
        ("failing_pixels".to_owned(), counts.failing as f64),
        ("shifted_pixels".to_owned(), counts.shifted as f64),
        (
            "shifted_fraction".to_owned(),
            if n == 0 {
                0.0
            } else {
                counts.shifted as f64 / n as f64
            },
        ),
        ("max_channel_delta".to_owned(), f64::from(counts.max_delta)),
        (
            "max_failing_delta".to_owned(),
            f64::from(counts.max_failing_delta),
        ),
    ]);
    if params.allow_shift {
        metrics.insert("missing_pixels".to_owned(), counts.missing as f64);
        metrics.insert("extra_pixels".to_owned(), counts.extra as f64);
    }

    let mut message = format!(
        "threshold: {} pixels differ by more than {t} ({} {})",
        counts.failing,
        if failing_ok {
            "limit"
        } else {
            "over the limit"
        },
        params.max_failing_pixels
    );
    if params.allow_shift {
        if counts.failing > 0 {
            message.push_str(&format!(
                " [{} missing from the actual, {} extra in it]",
                counts.missing, counts.extra
            ));
        }
        message.push_str(&format!(
            ", {} matched only through a 1-pixel shift ({} {shifted_limit} = {}% of {n})",
            counts.shifted,
            if shifted_ok {
                "limit"
            } else {
                "over the limit"
            },
            fraction * 100.0
        ));
    }
    if counts.failing > 0 {
        message.push_str("; worst ");
        message.push_str(&format_worst(&counts.worst, w, "Δ", |d| d.to_string()));
    } else if !shifted_ok {
        if let Some((x0, y0, x1, y1)) = counts.shifted_span {
            message.push_str(&format!(
                "; shifted pixels span ({x0},{y0})-({x1},{y1}): the picture has moved"
            ));
        }
    } else {
        message.push_str(&format!("; max channel Δ={}", counts.max_delta));
    }

    Comparison {
        passed,
        message,
        metrics,
        diff: counts.diff,
    }
}

/// What one pass over the pictures found.
struct Counts {
    /// Positions that do not match directly.
    over: u64,
    failing: u64,
    shifted: u64,
    missing: u64,
    extra: u64,
    max_delta: u8,
    max_failing_delta: u8,
    /// The largest failing deltas with their pixel indices.
    worst: Vec<(u8, usize)>,
    /// Bounding box of the shifted positions.
    shifted_span: Option<(usize, usize, usize, usize)>,
    diff: RgbaImage,
}

/// The diff paints failing positions at full ramp brightness, shifted ones at
/// half and differences within the threshold at a quarter, so that what
/// failed stands out from tolerated noise; equal pixels stay black.
fn count(params: &ThresholdParams, actual: &RgbaImage, reference: &RgbaImage) -> Counts {
    let (w, h) = reference.dimensions();
    let (w, h) = (w as usize, h as usize);
    let (a, r) = (actual.as_raw().as_slice(), reference.as_raw().as_slice());
    let t = params.channel;

    let full = ramp_table();
    let half = full.map(|c| c.map(|v| v / 2));
    let quarter = full.map(|c| c.map(|v| v / 4));

    let mut diff = vec![0u8; w * h * 4];
    let mut counts = Counts {
        over: 0,
        failing: 0,
        shifted: 0,
        missing: 0,
        extra: 0,
        max_delta: 0,
        max_failing_delta: 0,
        worst: Vec::new(),
        shifted_span: None,
        diff: RgbaImage::new(0, 0),
    };
    let mut worst = TopK::<3, u8>::new();

    for (i, ((pa, pr), out)) in a
        .chunks_exact(4)
        .zip(r.chunks_exact(4))
        .zip(diff.chunks_exact_mut(4))
        .enumerate()
    {
        let d = pixel_delta(pa, pr);
        counts.max_delta = counts.max_delta.max(d);
        let colour = if d <= t {
            quarter[usize::from(d)]
        } else {
            counts.over += 1;
            let (x, y) = (i % w, i / w);
            let forward = params.allow_shift && matches_nearby(pa, r, w, h, x, y, t);
            let backward = params.allow_shift && matches_nearby(pr, a, w, h, x, y, t);
            if forward && backward {
                counts.shifted += 1;
                counts.shifted_span = Some(match counts.shifted_span {
                    None => (x, y, x, y),
                    Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
                });
                half[usize::from(d)]
            } else {
                counts.failing += 1;
                counts.missing += u64::from(!backward);
                counts.extra += u64::from(!forward);
                counts.max_failing_delta = counts.max_failing_delta.max(d);
                worst.offer(d, i);
                full[usize::from(d)]
            }
        };
        out[..3].copy_from_slice(&colour);
        out[3] = 255;
    }
    counts.worst = worst.into_vec();
    counts.diff = RgbaImage::from_raw(w as u32, h as u32, diff)
        .unwrap_or_else(|| super::heat::marked_everywhere(w as u32, h as u32));
    counts
}

/// Whether `pixel` (4 bytes) is within `t` of some pixel of `other` in the
/// 8-neighbourhood of (x, y). The centre is skipped: the caller knows it
/// failed.
#[inline]
fn matches_nearby(
    pixel: &[u8],
    other: &[u8],
    w: usize,
    h: usize,
    x: usize,
    y: usize,
    t: u8,
) -> bool {
    let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
    let (y0, y1) = (y.saturating_sub(1), (y + 1).min(h - 1));
    for ny in y0..=y1 {
        let row = &other[ny * w * 4..(ny + 1) * w * 4];
        for nx in x0..=x1 {
            if (nx, ny) != (x, y) && pixel_delta(pixel, &row[nx * 4..nx * 4 + 4]) <= t {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::super::test_images::*;
    use super::super::{compare, Comparison, Method, ThresholdParams};
    use image::{Rgba, RgbaImage};

    fn threshold(channel: u8, max_failing_pixels: u64) -> Method {
        Method::Threshold(ThresholdParams {
            channel,
            max_failing_pixels,
            allow_shift: true,
            max_shifted_fraction: 0.02,
        })
    }

    fn metric(c: &Comparison, name: &str) -> f64 {
        c.metrics[name]
    }

    /// Adds noise of at most `amplitude` to every channel but alpha.
    fn jitter(image: &RgbaImage, amplitude: u8, seed: u64) -> RgbaImage {
        let mut noise = Noise::new(seed);
        let mut out = image.clone();
        for p in out.pixels_mut() {
            for c in &mut p.0[..3] {
                let span = u16::from(amplitude) * 2 + 1;
                let offset = i16::from(noise.next_u8()) % span as i16 - i16::from(amplitude);
                *c = (i16::from(*c) + offset).clamp(0, 255) as u8;
            }
        }
        out
    }

    #[test]
    fn noise_within_the_channel_threshold_passes() {
        let reference = scene(64, 48);
        let actual = jitter(&reference, 2, 7);
        assert!(crate::gate::compare::differing_pixels(&actual, &reference) > 1000);
        let c = compare(&threshold(2, 0), &actual, &reference);
        assert!(c.passed, "{}", c.message);
        assert_eq!(metric(&c, "failing_pixels"), 0.0);
        assert_eq!(metric(&c, "shifted_pixels"), 0.0);
        assert_eq!(metric(&c, "max_channel_delta"), 2.0);
        // One more level of noise is over the threshold somewhere.
        let c = compare(&threshold(1, 0), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
    }

    #[test]
    fn one_pixel_off_by_three_fails_unless_budgeted() {
        let reference = scene(64, 48);
        let mut actual = reference.clone();
        // (10,10) lies in the smooth gradient, whose neighbours differ by
        // about 4 levels a pixel in red: choose a change no neighbour has.
        let p = actual.get_pixel_mut(10, 10);
        p.0[1] += 3;
        let c = compare(&threshold(2, 0), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert_eq!(metric(&c, "failing_pixels"), 1.0);
        assert_eq!(metric(&c, "max_failing_delta"), 3.0);
        assert!(c.message.contains("worst Δ=3 at (10,10)"), "{}", c.message);
        assert!(
            c.message.contains("1 pixels differ by more than 2"),
            "{}",
            c.message
        );
        assert_eq!(c.diff.get_pixel(10, 10).0[..3], super::ramp_table()[3]);

        let c = compare(&threshold(2, 1), &actual, &reference);
        assert!(c.passed, "{}", c.message);
        assert_eq!(metric(&c, "failing_pixels"), 1.0);
    }

    /// A dark object on a light background, covering x < `edge` on each row.
    fn silhouette(w: u32, h: u32, edge: impl Fn(u32) -> u32) -> RgbaImage {
        RgbaImage::from_fn(w, h, |x, y| {
            if x < edge(y) {
                Rgba([30, 60, 90, 255])
            } else {
                Rgba([220, 220, 200, 255])
            }
        })
    }

    #[test]
    fn an_edge_moved_by_one_pixel_on_a_short_stretch_passes_as_shifted() {
        let reference = silhouette(64, 64, |_| 30);
        let actual = silhouette(64, 64, |y| if (20..25).contains(&y) { 31 } else { 30 });
        let strict = Method::Threshold(ThresholdParams {
            channel: 2,
            max_failing_pixels: 0,
            allow_shift: false,
            max_shifted_fraction: 0.02,
        });
        let c = compare(&strict, &actual, &reference);
        assert!(!c.passed, "without the shift the edge fails: {}", c.message);
        assert_eq!(metric(&c, "failing_pixels"), 5.0);

        let c = compare(&threshold(2, 0), &actual, &reference);
        assert!(c.passed, "{}", c.message);
        assert_eq!(metric(&c, "failing_pixels"), 0.0);
        assert_eq!(metric(&c, "shifted_pixels"), 5.0);
        // And the other way round: the edge moved left.
        let c = compare(&threshold(2, 0), &reference, &actual);
        assert!(c.passed, "{}", c.message);
        assert_eq!(metric(&c, "shifted_pixels"), 5.0);
    }

    fn with_vertical_line(image: &RgbaImage, x: u32, colour: [u8; 4]) -> RgbaImage {
        let mut out = image.clone();
        for y in 8..40 {
            out.put_pixel(x, y, Rgba(colour));
        }
        out
    }

    #[test]
    fn a_thin_line_missing_from_the_actual_fails() {
        let background = solid(48, 48, [20, 20, 20, 255]);
        let reference = with_vertical_line(&background, 24, [250, 250, 250, 255]);
        let actual = background;
        let c = compare(&threshold(2, 0), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert_eq!(metric(&c, "failing_pixels"), 32.0);
        assert_eq!(metric(&c, "missing_pixels"), 32.0);
        assert_eq!(metric(&c, "extra_pixels"), 0.0);
        assert!(
            c.message.contains("32 missing from the actual"),
            "{}",
            c.message
        );
        assert!(c.message.contains("(24,8)"), "{}", c.message);
    }

    #[test]
    fn an_extra_thin_line_in_the_actual_fails() {
        let reference = solid(48, 48, [20, 20, 20, 255]);
        let actual = with_vertical_line(&reference, 5, [250, 20, 20, 255]);
        let c = compare(&threshold(2, 0), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert_eq!(metric(&c, "failing_pixels"), 32.0);
        assert_eq!(metric(&c, "extra_pixels"), 32.0);
        assert_eq!(metric(&c, "missing_pixels"), 0.0);
    }

    #[test]
    fn a_thin_line_moved_by_one_pixel_is_shifted_not_failing() {
        // 96x96, so that 64 shifted pixels are within 2 %.
        let background = solid(96, 96, [20, 20, 20, 255]);
        let reference = with_vertical_line(&background, 24, [250, 250, 250, 255]);
        let actual = with_vertical_line(&background, 25, [250, 250, 250, 255]);
        let c = compare(&threshold(2, 0), &actual, &reference);
        assert!(c.passed, "{}", c.message);
        assert_eq!(metric(&c, "shifted_pixels"), 64.0);
    }

    #[test]
    fn a_whole_picture_shifted_by_one_pixel_fails_through_the_shift_bound() {
        let w = 64;
        let reference = noisy(w + 1, 48, 3);
        // actual(x, y) = reference(x + 1, y), both cropped to w columns.
        let actual = image::imageops::crop_imm(&reference, 1, 0, w, 48).to_image();
        let reference = image::imageops::crop_imm(&reference, 0, 0, w, 48).to_image();
        let c = compare(&threshold(2, 0), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert!(
            metric(&c, "shifted_pixels") > f64::from(47 * 48),
            "{}",
            c.message
        );
        // The first and last columns have no partner; noise may rarely
        // match in place or nearby.
        assert!(
            metric(&c, "failing_pixels") <= 2.0 * 48.0 + 2.0,
            "{}",
            c.message
        );
        assert!(
            metric(&c, "failing_pixels") >= 2.0 * 48.0 - 2.0,
            "{}",
            c.message
        );
        assert!(metric(&c, "shifted_fraction") > 0.9);
        assert!(c.message.contains("over the limit 61"), "{}", c.message);

        // With a whole-picture budget the failing column is what remains.
        let lenient = Method::Threshold(ThresholdParams {
            channel: 2,
            max_failing_pixels: 1000,
            allow_shift: true,
            max_shifted_fraction: 1.0,
        });
        assert!(compare(&lenient, &actual, &reference).passed);
    }

    #[test]
    fn the_shift_bound_alone_fails_and_says_where_the_shift_is() {
        // Noise moved left by one pixel inside a frame of unmoved border
        // pixels. Column 1 equals column 0, so even the left border of the
        // moved region finds its partner: nothing fails outright.
        let mut reference = noisy(32, 32, 11);
        for y in 0..32 {
            let p = *reference.get_pixel(0, y);
            reference.put_pixel(1, y, p);
        }
        let actual = RgbaImage::from_fn(32, 32, |x, y| {
            if (1..31).contains(&x) && (1..31).contains(&y) {
                *reference.get_pixel(x + 1, y)
            } else {
                *reference.get_pixel(x, y)
            }
        });
        let c = compare(&threshold(0, 0), &actual, &reference);
        assert!(!c.passed, "{}", c.message);
        assert_eq!(metric(&c, "failing_pixels"), 0.0, "{}", c.message);
        assert!(metric(&c, "shifted_pixels") > 800.0, "{}", c.message);
        assert!(c.message.contains("over the limit 20"), "{}", c.message);
        assert!(c.message.contains("the picture has moved"), "{}", c.message);
    }

    #[test]
    fn size_mismatch_fails_without_panicking() {
        let c = compare(
            &threshold(2, 0),
            &solid(10, 10, [0; 4]),
            &solid(11, 10, [0; 4]),
        );
        assert!(!c.passed);
        assert!(
            c.message.contains("10x10") && c.message.contains("11x10"),
            "{}",
            c.message
        );
    }

    #[test]
    fn an_invalid_fraction_fails_with_a_message() {
        let method = Method::Threshold(ThresholdParams {
            channel: 2,
            max_failing_pixels: 0,
            allow_shift: true,
            max_shifted_fraction: f64::NAN,
        });
        let a = scene(8, 8);
        let c = compare(&method, &a, &a);
        assert!(!c.passed);
        assert!(c.message.contains("max_shifted_fraction"), "{}", c.message);
    }

    #[test]
    fn pictures_of_one_row_or_column_work() {
        let a = noisy(1, 17, 5);
        let b = noisy(1, 17, 6);
        let c = compare(&threshold(0, 0), &a, &b);
        assert!(!c.passed);
        let a = noisy(17, 1, 5);
        assert!(compare(&threshold(0, 0), &a, &a).passed);
    }
}
