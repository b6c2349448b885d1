//! Difference pictures (`diff.png`): black where the pictures agree, a colour
//! ramp (violet → magenta → red → yellow → white) by the size of the
//! difference.
//!
//! The ramp is logarithmic in the difference so that a difference of 1 or 2
//! levels, which is what drivers usually disagree by, is still visible next
//! to a difference of 200.

use image::{Rgba, RgbaImage};

/// Colour stops of the ramp: (position 0..=1, RGB).
const STOPS: [(f32, [f32; 3]); 5] = [
    (0.0, [48.0, 0.0, 96.0]),
    (0.35, [170.0, 0.0, 170.0]),
    (0.6, [255.0, 60.0, 60.0]),
    (0.85, [255.0, 210.0, 0.0]),
    (1.0, [255.0, 255.0, 255.0]),
];

/// The ramp's colour for a difference of `level` (0..=255); 0 is black.
pub(super) fn ramp(level: u8) -> [u8; 3] {
    if level == 0 {
        return [0, 0, 0];
    }
    let t = (1.0 + f32::from(level)).ln() / 256f32.ln();
    for pair in STOPS.windows(2) {
        let ((t0, c0), (t1, c1)) = (pair[0], pair[1]);
        if t <= t1 {
            let f = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
            return std::array::from_fn(|i| (c0[i] + (c1[i] - c0[i]) * f).round() as u8);
        }
    }
    [255, 255, 255]
}

/// The ramp for every level, so that painting is one table look-up a pixel.
pub(super) fn ramp_table() -> [[u8; 3]; 256] {
    std::array::from_fn(|i| ramp(i as u8))
}

/// A heat map of the largest per-channel difference at each pixel.
///
/// The map has the size of `b` (the reference, in [`super::compare`]'s
/// argument order); pictures of different sizes are marked everywhere.
pub fn diff_heatmap(a: &RgbaImage, b: &RgbaImage) -> RgbaImage {
    if a.dimensions() != b.dimensions() {
        return marked_everywhere(b.width(), b.height());
    }
    let deltas = channel_deltas(a.as_raw(), b.as_raw());
    from_levels(b.width(), b.height(), &deltas)
}

/// The largest absolute channel difference of each pixel.
pub(super) fn channel_deltas(a: &[u8], b: &[u8]) -> Vec<u8> {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .map(|(pa, pb)| pixel_delta(pa, pb))
        .collect()
}

/// The largest absolute channel difference of two RGBA pixels (slices of 4).
#[inline(always)]
pub(super) fn pixel_delta(pa: &[u8], pb: &[u8]) -> u8 {
    let d0 = pa[0].abs_diff(pb[0]);
    let d1 = pa[1].abs_diff(pb[1]);
    let d2 = pa[2].abs_diff(pb[2]);
    let d3 = pa[3].abs_diff(pb[3]);
    d0.max(d1).max(d2.max(d3))
}

/// Paints one level (0..=255) a pixel through the ramp.
pub(super) fn from_levels(width: u32, height: u32, levels: &[u8]) -> RgbaImage {
    let table = ramp_table();
    let mut raw = Vec::with_capacity(levels.len() * 4);
    for &level in levels {
        let [r, g, b] = table[usize::from(level)];
        raw.extend_from_slice(&[r, g, b, 255]);
    }
    RgbaImage::from_raw(width, height, raw).unwrap_or_else(|| marked_everywhere(width, height))
}

/// The diff of pictures that cannot be compared pixel by pixel: every pixel
/// at the top of the ramp.
pub(super) fn marked_everywhere(width: u32, height: u32) -> RgbaImage {
    let [r, g, b] = ramp(255);
    RgbaImage::from_pixel(width, height, Rgba([r, g, b, 255]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_is_black_only_at_zero_and_brightens() {
        assert_eq!(ramp(0), [0, 0, 0]);
        let brightness = |l: u8| ramp(l).iter().map(|&c| u32::from(c)).sum::<u32>();
        assert!(brightness(1) >= 60, "a 1-level difference must be visible");
        let mut last = 0;
        for level in 1..=255u8 {
            let b = brightness(level);
            assert!(b >= last, "ramp darkens at {level}");
            last = b;
        }
        assert_eq!(ramp(255), [255, 255, 255]);
    }

    #[test]
    fn heatmap_is_black_where_equal_and_marks_differences() {
        let a = RgbaImage::from_pixel(4, 3, Rgba([10, 20, 30, 255]));
        let mut b = a.clone();
        b.get_pixel_mut(2, 1).0[1] = 120;
        let map = diff_heatmap(&a, &b);
        assert_eq!(map.dimensions(), (4, 3));
        for (x, y, p) in map.enumerate_pixels() {
            if (x, y) == (2, 1) {
                let [r, g, b] = ramp(100);
                assert_eq!(p.0, [r, g, b, 255]);
            } else {
                assert_eq!(p.0, [0, 0, 0, 255]);
            }
        }
        let mismatch = diff_heatmap(&RgbaImage::new(2, 2), &b);
        assert_eq!(mismatch.dimensions(), (4, 3));
    }
}
