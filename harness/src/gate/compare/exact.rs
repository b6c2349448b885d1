//! `exact`: every byte equal. For pictures that must be bit-identical, such as
//! a software rasteriser against its own blessed output.

use std::collections::BTreeMap;

use image::RgbaImage;

use super::heat::{from_levels, pixel_delta};
use super::{format_worst, Comparison, TopK};

/// Sizes must already match (checked by [`super::compare`]).
pub(super) fn compare(actual: &RgbaImage, reference: &RgbaImage) -> Comparison {
    let (w, h) = reference.dimensions();
    let (a, r) = (actual.as_raw(), reference.as_raw());
    let mut levels = vec![0u8; r.len() / 4];
    let mut differing = 0u64;
    let mut max_delta = 0u8;
    let mut worst = TopK::<3, u8>::new();
    // Whole-buffer equality is a memcmp; only walk pixels when it fails.
    if a != r {
        for (i, (pa, pr)) in a.chunks_exact(4).zip(r.chunks_exact(4)).enumerate() {
            if pa != pr {
                // The pixels differ, so d >= 1: the diff marks it.
                let d = pixel_delta(pa, pr);
                levels[i] = d;
                differing += 1;
                max_delta = max_delta.max(d);
                worst.offer(d, i);
            }
        }
    }
    let metrics = BTreeMap::from([
        ("differing_pixels".to_owned(), differing as f64),
        ("max_channel_delta".to_owned(), f64::from(max_delta)),
    ]);
    let message = if differing == 0 {
        "exact: identical".to_owned()
    } else {
        format!(
            "exact: {differing} pixels differ (limit 0), max channel Δ={max_delta}; worst {}",
            format_worst(&worst.into_vec(), w, "Δ", |d| d.to_string())
        )
    };
    Comparison {
        passed: differing == 0,
        message,
        metrics,
        diff: from_levels(w, h, &levels),
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_images::*;
    use super::super::{compare, Method};

    #[test]
    fn identical_pictures_pass() {
        let a = scene(40, 30);
        let c = compare(&Method::Exact, &a, &a.clone());
        assert!(c.passed, "{}", c.message);
        assert_eq!(c.metrics["differing_pixels"], 0.0);
        assert_eq!(c.metrics["max_channel_delta"], 0.0);
        assert!(c.diff.pixels().all(|p| p.0 == [0, 0, 0, 255]));
    }

    #[test]
    fn one_changed_byte_fails_and_says_where() {
        let reference = scene(40, 30);
        let mut actual = reference.clone();
        let p = actual.get_pixel_mut(17, 23);
        p.0[2] = p.0[2].wrapping_add(1);
        let c = compare(&Method::Exact, &actual, &reference);
        assert!(!c.passed);
        assert_eq!(c.metrics["differing_pixels"], 1.0);
        assert_eq!(c.metrics["max_channel_delta"], 1.0);
        assert!(c.message.contains("(17,23)"), "{}", c.message);
        assert!(c.message.contains("1 pixels differ"), "{}", c.message);
        assert_ne!(c.diff.get_pixel(17, 23).0, [0, 0, 0, 255]);
        assert_eq!(c.diff.get_pixel(16, 23).0, [0, 0, 0, 255]);
    }

    #[test]
    fn alpha_counts() {
        let reference = solid(4, 4, [1, 2, 3, 255]);
        let mut actual = reference.clone();
        actual.get_pixel_mut(0, 3).0[3] = 0;
        let c = compare(&Method::Exact, &actual, &reference);
        assert!(!c.passed);
        assert_eq!(c.metrics["max_channel_delta"], 255.0);
        assert!(c.message.contains("Δ=255 at (0,3)"), "{}", c.message);
    }
}
