//! Mip chains built on the CPU, so that every device samples the same texels.
//!
//! Why integer maths: the references are blessed on one machine and compared
//! on others, so the chain must be bit-identical everywhere. `powf` is not
//! correctly rounded on every libm, so the sRGB transfer function lives in
//! two precomputed tables (generated once by the Python snippet below) and
//! everything else is integer arithmetic.
//!
//! Filter: 2x2 box in linear light. A level of size `w x h` is made from the
//! level above by averaging source texels `(2x, 2y) .. (2x+1, 2y+1)`, with the
//! `+1` clamped to the last row/column (so a 1-wide level averages a texel
//! with itself, and the last column of an odd width is dropped, as GL's
//! `glGenerateMipmap` does). Colour is averaged in linear light (fixed point,
//! 2^20 = 1.0) and alpha linearly (fixed point, 2^12 = 1/255). Each level is
//! made from the previous level's fixed-point values, not from its rounded
//! bytes, so rounding does not accumulate down the chain.
//!
//! ```text
//! S = 1 << 20
//! to_lin = lambda c: c/12.92 if c <= 0.04045 else ((c+0.055)/1.055)**2.4
//! SRGB_TO_LINEAR  = [round(to_lin(i/255)*S) for i in range(256)]
//! LINEAR_BOUNDARY = [round(to_lin((i+0.5)/255)*S) for i in range(255)]
//! ```

/// Fixed-point scale of linear colour values: `LINEAR_ONE` is 1.0.
pub(crate) const LINEAR_ONE: u32 = 1 << 20;
/// Fixed-point shift of alpha values: alpha byte `a` is stored as `a << 12`.
const ALPHA_SHIFT: u32 = 12;

/// Decodes an sRGB byte to linear light (fixed point, [`LINEAR_ONE`] = 1.0).
pub(crate) fn srgb_to_linear(c: u8) -> u32 {
    SRGB_TO_LINEAR[c as usize]
}

/// Encodes linear light (fixed point) to the nearest sRGB byte: the number
/// of decision boundaries (sRGB midpoints `i + 0.5`) at or below the value.
pub(crate) fn linear_to_srgb(l: u32) -> u8 {
    // At most 255 boundaries, so the count fits a byte.
    LINEAR_BOUNDARY.partition_point(|&b| b <= l) as u8
}

/// Encodes a linear float in 0..=1 (clamped; NaN → 0) to an sRGB byte, for
/// material colours. Multiplication and `round` are exact IEEE operations,
/// so this is as deterministic as the tables.
pub(crate) fn linear_f32_to_srgb(v: f32) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    linear_to_srgb((v * LINEAR_ONE as f32).round() as u32)
}

/// Number of levels of a full chain down to 1x1.
pub fn mip_level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// Builds the full mip chain of an RGBA8 sRGB image, level 0 (the input)
/// first, then each level `max(1, w >> l) x max(1, h >> l)` down to 1x1.
///
/// # Panics
///
/// If `level0.len() != width * height * 4` or either size is 0: callers pass
/// what a decoder produced, so a mismatch is a bug, not bad input.
pub fn build_mip_chain(width: u32, height: u32, level0: Vec<u8>) -> Vec<Vec<u8>> {
    assert!(width > 0 && height > 0, "mip chain of an empty image");
    assert_eq!(
        level0.len() as u64,
        u64::from(width) * u64::from(height) * 4,
        "level 0 is not width * height * 4 bytes"
    );
    let levels = mip_level_count(width, height) as usize;
    let mut chain = Vec::with_capacity(levels);
    // Fixed-point working copy: RGB linear, A shifted.
    let mut cur: Vec<u32> = level0
        .chunks_exact(4)
        .flat_map(|p| {
            [
                srgb_to_linear(p[0]),
                srgb_to_linear(p[1]),
                srgb_to_linear(p[2]),
                u32::from(p[3]) << ALPHA_SHIFT,
            ]
        })
        .collect();
    chain.push(level0);
    let (mut w, mut h) = (width as usize, height as usize);
    while chain.len() < levels {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut next = vec![0u32; nw * nh * 4];
        for y in 0..nh {
            let y0 = (2 * y).min(h - 1);
            let y1 = (2 * y + 1).min(h - 1);
            for x in 0..nw {
                let x0 = (2 * x).min(w - 1);
                let x1 = (2 * x + 1).min(w - 1);
                let taps = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)];
                for c in 0..4 {
                    // Four values of at most 255 << 12 or 2^20: no overflow.
                    let sum: u32 = taps
                        .iter()
                        .map(|&(sx, sy)| cur[(sy * w + sx) * 4 + c])
                        .sum();
                    next[(y * nw + x) * 4 + c] = (sum + 2) / 4;
                }
            }
        }
        chain.push(encode(&next));
        cur = next;
        (w, h) = (nw, nh);
    }
    chain
}

/// Fixed-point working values back to RGBA8 sRGB bytes.
fn encode(fixed: &[u32]) -> Vec<u8> {
    fixed
        .chunks_exact(4)
        .flat_map(|p| {
            let a = (p[3] + (1 << (ALPHA_SHIFT - 1))) >> ALPHA_SHIFT;
            [
                linear_to_srgb(p[0]),
                linear_to_srgb(p[1]),
                linear_to_srgb(p[2]),
                a.min(255) as u8,
            ]
        })
        .collect()
}

pub(crate) const SRGB_TO_LINEAR: [u32; 256] = [
    0, 318, 637, 955, 1273, 1591, 1910, 2228, 2546, 2864, 3183, 3509, 3855, 4220, 4605, 5009, 5433,
    5878, 6343, 6828, 7335, 7863, 8413, 8984, 9578, 10193, 10832, 11492, 12176, 12883, 13614,
    14368, 15145, 15947, 16773, 17624, 18499, 19399, 20324, 21274, 22250, 23251, 24278, 25331,
    26410, 27516, 28648, 29807, 30993, 32205, 33445, 34713, 36008, 37331, 38681, 40060, 41467,
    42903, 44367, 45860, 47381, 48932, 50512, 52121, 53760, 55428, 57127, 58855, 60613, 62402,
    64221, 66071, 67951, 69862, 71805, 73778, 75783, 77819, 79886, 81985, 84117, 86280, 88475,
    90702, 92962, 95254, 97579, 99937, 102328, 104751, 107208, 109698, 112222, 114779, 117370,
    119994, 122653, 125345, 128072, 130833, 133628, 136458, 139323, 142222, 145156, 148125, 151130,
    154169, 157244, 160355, 163501, 166683, 169900, 173154, 176443, 179769, 183131, 186530, 189964,
    193436, 196944, 200489, 204072, 207691, 211347, 215041, 218772, 222540, 226346, 230190, 234071,
    237991, 241948, 245944, 249978, 254050, 258161, 262310, 266498, 270724, 274990, 279294, 283637,
    288020, 292442, 296903, 301404, 305944, 310523, 315143, 319802, 324502, 329241, 334021, 338840,
    343700, 348601, 353542, 358523, 363546, 368609, 373713, 378858, 384044, 389271, 394539, 399849,
    405201, 410594, 416028, 421504, 427022, 432582, 438184, 443828, 449515, 455243, 461014, 466827,
    472683, 478582, 484523, 490507, 496534, 502604, 508717, 514873, 521072, 527315, 533601, 539930,
    546303, 552720, 559181, 565685, 572234, 578826, 585462, 592143, 598868, 605637, 612451, 619309,
    626211, 633159, 640151, 647188, 654270, 661397, 668569, 675786, 683048, 690356, 697709, 705108,
    712552, 720042, 727577, 735159, 742786, 750459, 758178, 765944, 773755, 781613, 789517, 797468,
    805465, 813509, 821599, 829736, 837920, 846151, 854429, 862753, 871125, 879545, 888011, 896525,
    905086, 913695, 922351, 931055, 939807, 948606, 957453, 966349, 975292, 984283, 993323,
    1002411, 1011547, 1020731, 1029964, 1039246, 1048576,
];

pub(crate) const LINEAR_BOUNDARY: [u32; 255] = [
    159, 477, 796, 1114, 1432, 1750, 2069, 2387, 2705, 3024, 3343, 3680, 4035, 4410, 4804, 5219,
    5653, 6108, 6583, 7079, 7597, 8135, 8696, 9278, 9883, 10510, 11159, 11832, 12527, 13246, 13988,
    14754, 15543, 16357, 17196, 18058, 18946, 19858, 20796, 21759, 22747, 23761, 24801, 25867,
    26960, 28079, 29224, 30396, 31596, 32822, 34076, 35357, 36666, 38003, 39367, 40760, 42181,
    43631, 45110, 46617, 48153, 49718, 51313, 52937, 54590, 56274, 57987, 59730, 61504, 63308,
    65142, 67007, 68903, 70830, 72787, 74776, 76797, 78848, 80932, 83047, 85194, 87373, 89585,
    91828, 94104, 96413, 98754, 101128, 103535, 105976, 108449, 110956, 113496, 116070, 118678,
    121319, 123995, 126704, 129448, 132226, 135039, 137886, 140768, 143685, 146636, 149623, 152645,
    155702, 158795, 161923, 165087, 168287, 171522, 174794, 178102, 181446, 184826, 188242, 191696,
    195186, 198712, 202276, 205877, 209514, 213189, 216901, 220651, 224438, 228263, 232126, 236026,
    239965, 243942, 247956, 252009, 256101, 260231, 264399, 268606, 272852, 277137, 281461, 285824,
    290226, 294667, 299148, 303669, 308229, 312828, 317468, 322147, 326866, 331626, 336425, 341265,
    346145, 351066, 356027, 361029, 366072, 371156, 376280, 381446, 386652, 391900, 397189, 402520,
    407892, 413306, 418761, 424258, 429797, 435378, 441001, 446666, 452374, 458123, 463915, 469750,
    475627, 481547, 487510, 493515, 499563, 505655, 511789, 517967, 524188, 530452, 536760, 543111,
    549506, 555945, 562428, 568954, 575524, 582139, 588797, 595500, 602247, 609038, 615874, 622755,
    629680, 636649, 643664, 650723, 657828, 664977, 672172, 679411, 686697, 694027, 701403, 708824,
    716291, 723804, 731362, 738966, 746617, 754313, 762055, 769844, 777678, 785559, 793487, 801460,
    809481, 817548, 825662, 833822, 842029, 850284, 858585, 866933, 875329, 883772, 892262, 900799,
    909384, 918017, 926697, 935425, 944200, 953024, 961895, 970814, 979782, 988797, 997861,
    1006973, 1016133, 1025342, 1034599, 1043905,
];

#[cfg(test)]
mod tests {
    use super::*;

    fn level_size(w: u32, h: u32, l: usize) -> (u32, u32) {
        ((w >> l).max(1), (h >> l).max(1))
    }

    #[test]
    fn tables_round_trip_every_byte() {
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(c)), c);
        }
        assert_eq!(srgb_to_linear(255), LINEAR_ONE);
        assert!(LINEAR_BOUNDARY.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn level_count_and_sizes_including_npot() {
        for &(w, h, n) in &[
            (1, 1, 1),
            (2, 1, 2),
            (4, 4, 3),
            (5, 3, 3),
            (1024, 1, 11),
            (7, 100, 7),
        ] {
            let chain = build_mip_chain(w, h, vec![0; (w * h * 4) as usize]);
            assert_eq!(chain.len(), n, "{w}x{h}");
            for (l, level) in chain.iter().enumerate() {
                let (lw, lh) = level_size(w, h, l);
                assert_eq!(level.len(), (lw * lh * 4) as usize, "{w}x{h} level {l}");
            }
            assert_eq!(chain.last().map(Vec::len), Some(4));
        }
    }

    #[test]
    fn constant_colour_stays_constant() {
        let px = [200u8, 17, 90, 128];
        let (w, h) = (13, 6);
        let level0: Vec<u8> = (0..w * h).flat_map(|_| px).collect();
        for level in build_mip_chain(w, h, level0) {
            assert!(level.chunks_exact(4).all(|p| p == px));
        }
    }

    #[test]
    fn black_white_checker_averages_to_linear_half() {
        let (w, h) = (8u32, 8u32);
        let level0: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let v = if (i % w + i / w) % 2 == 0 { 255 } else { 0 };
                [v, v, v, 255]
            })
            .collect();
        let chain = build_mip_chain(w, h, level0);
        for level in &chain[1..] {
            // Linear 0.5 is sRGB 0.7354 = 187.5/255, which rounds to 188.
            assert!(level.chunks_exact(4).all(|p| p == [188, 188, 188, 255]));
        }
    }

    #[test]
    fn deterministic_bytes() {
        // A fixed pseudo-random image; the digest pins the exact output so a
        // change of maths (or platform) shows up as a test failure.
        let (w, h) = (37u32, 21u32);
        let mut s = 0x1234_5678u32;
        let level0: Vec<u8> = (0..w * h * 4)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                (s >> 24) as u8
            })
            .collect();
        let a = build_mip_chain(w, h, level0.clone());
        let b = build_mip_chain(w, h, level0);
        assert_eq!(a, b);
        // FNV-1a over every level.
        let digest = a.iter().flatten().fold(0xcbf2_9ce4_8422_2325u64, |d, &x| {
            (d ^ u64::from(x)).wrapping_mul(0x100_0000_01b3)
        });
        assert_eq!(digest, EXPECTED_DIGEST, "digest {digest:#x}");
    }

    const EXPECTED_DIGEST: u64 = 0x35cb_d44f_82bd_843f;
}
