//! Image comparison methods, chosen per fixture in the suite manifest.
//!
//! [`compare`] judges a rendered picture (`actual`) against its blessed
//! reference with one [`Method`] and returns a [`Comparison`]: the verdict, a
//! one-line message for a person, numeric metrics for `results.json`, and a
//! difference picture for `diff.png`. Every function here takes untrusted
//! input (a reference PNG from disk, a picture from a driver under test) and
//! never panics on it: a size mismatch is a failed comparison, not an error.
//!
//! Images are RGBA8, sRGB-encoded, exactly as read back from the GPU.
//! `exact` and `threshold` compare all four channels (a driver that writes a
//! wrong alpha is wrong); `ssim` and `flip` judge what a person sees, so they
//! compare RGB only.
//!
//! # Metrics (keys of [`Comparison::metrics`], stable for `results.json`)
//!
//! - `exact`: `differing_pixels`, `max_channel_delta`.
//! - `threshold`: `failing_pixels` (the budgeted count), `shifted_pixels`,
//!   `shifted_fraction`, `over_threshold_pixels` (failing the same-position
//!   compare, before the shift), `max_channel_delta`, `max_failing_delta`,
//!   and with `allow_shift` `missing_pixels` / `extra_pixels` (see
//!   `threshold.rs` for the exact semantics).
//! - `ssim`: `ssim`.
//! - `flip`: `flip_mean`, `flip_p<NN>` (`flip_p99` for percentile 0.99,
//!   `flip_p99_5` for 0.995), `flip_max`.
//! - any method, sizes differ: `actual_width`, `actual_height`,
//!   `reference_width`, `reference_height`.

pub mod envelope;
pub mod envelope_checks;
mod exact;
mod flip;
mod heat;
mod method;
mod png_io;
mod ssim;
mod threshold;

use std::collections::BTreeMap;

use image::RgbaImage;

pub use heat::diff_heatmap;
pub use method::{FlipParams, Method, SsimParams, ThresholdParams};
pub use png_io::{
    link_picture, load_png, load_reference, save_png, save_working_png, ImageFileError,
    MAX_DECODED_BYTES, MAX_DIMENSION,
};

/// The verdict of one comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Whether the picture is within the method's tolerance.
    pub passed: bool,
    /// One line for a person: the measured value, the limit, and (on a
    /// failure) where the worst pixels are.
    pub message: String,
    /// Numeric results by stable snake_case names (`failing_pixels`,
    /// `shifted_pixels`, `max_channel_delta`, `ssim`, `flip_mean`,
    /// `flip_p99`, ...), written into `results.json`.
    pub metrics: BTreeMap<String, f64>,
    /// A heat map the size of the reference, usable as `diff.png`: black
    /// where the pictures agree, brighter with larger differences (for FLIP,
    /// its error map through the magma colour map).
    pub diff: RgbaImage,
}

/// Compares `actual` with `reference` under `method`.
///
/// Never panics on its input: pictures of different sizes give a failed
/// comparison that names both sizes, with a diff the size of the reference
/// marked everywhere.
pub fn compare(method: &Method, actual: &RgbaImage, reference: &RgbaImage) -> Comparison {
    if actual.dimensions() != reference.dimensions() {
        return size_mismatch(method_name(method), actual, reference);
    }
    match method {
        Method::Exact => exact::compare(actual, reference),
        Method::Threshold(params) => threshold::compare(params, actual, reference),
        Method::Ssim(params) => ssim::compare(params, actual, reference),
        Method::Flip(params) => flip::compare(params, actual, reference),
        // The caller loads the envelope beside the reference and calls
        // `envelope::compare`; without it nothing can pass.
        Method::Envelope(_) => Comparison {
            passed: false,
            message: "envelope: no envelope was loaded for this reference".into(),
            metrics: BTreeMap::new(),
            diff: RgbaImage::new(actual.width(), actual.height()),
        },
    }
}

/// FNV-1a of the pixels and the size, as reference and envelope sidecars
/// record it: lets a run see whether a reference is the picture bless took
/// and the one an envelope was built around, without keeping both.
/// Byte-serial (0.3 ms for 256x256): per reference, not per case.
pub fn digest(img: &RgbaImage) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in img.as_raw() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{:016x}-{}x{}", h, img.width(), img.height())
}

/// A case's picture digest (`picture_digest` in the results): BLAKE3 of
/// the pixels (truncated) and the size, in a form that cannot be taken for
/// a [`digest`]. The parent's equivalence check and bless compare these;
/// one is taken for every drawn case, where FNV-1a's 0.3 ms was a third of
/// the harness's own time per case.
pub fn picture_digest(img: &RgbaImage) -> String {
    let hash = blake3::hash(img.as_raw());
    let hex = hash.to_hex();
    format!("b3-{}-{}x{}", &hex[..16], img.width(), img.height())
}

/// Whether `recorded` (a case's `picture_digest`) is `img`'s, in the form it
/// was recorded in: run folders written before the BLAKE3 digest hold
/// [`digest`]s.
pub fn is_picture_digest_of(recorded: &str, img: &RgbaImage) -> bool {
    if recorded.starts_with("b3-") {
        picture_digest(img) == recorded
    } else {
        digest(img) == recorded
    }
}

/// What a reference's provenance sidecar (`msaa-N.png.json`) says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Provenance {
    /// The driver and driver version it was blessed on.
    pub driver: String,
    pub driver_version: String,
    /// The picture's digest, as blessed (sidecars written before vkgate
    /// recorded it have none).
    pub picture_digest: Option<String>,
    /// The blessing host's CPU vector features (`host_cpu_features`;
    /// sidecars written before vkgate recorded them have none).
    pub host_cpu_features: Option<String>,
}

/// The provenance sidecar of a reference; `None` when it has none.
pub fn provenance(reference: &std::path::Path) -> Option<Provenance> {
    let text = png_io::read_sidecar_text(&reference.with_extension("png.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    Some(Provenance {
        driver: v["driver"].as_str()?.to_string(),
        driver_version: v["driver_version"].as_str().unwrap_or("").to_string(),
        picture_digest: v["picture_digest"].as_str().map(str::to_string),
        host_cpu_features: v["host_cpu_features"].as_str().map(str::to_string),
    })
}

/// The number of pixels in which any byte differs.
///
/// Used for the determinism check (`unstable: N pixels differ between
/// repeats`) and for bit-exact equivalence of render-pass configurations.
/// Pictures of different sizes differ everywhere: the result is then the
/// larger of the two pixel counts (so the function stays symmetric).
pub fn differing_pixels(a: &RgbaImage, b: &RgbaImage) -> u64 {
    if a.dimensions() != b.dimensions() {
        return pixel_count(a).max(pixel_count(b));
    }
    if a.as_raw() == b.as_raw() {
        return 0;
    }
    a.as_raw()
        .chunks_exact(4)
        .zip(b.as_raw().chunks_exact(4))
        .filter(|(pa, pb)| pa != pb)
        .count() as u64
}

/// The name a manifest uses for `method`, for messages.
fn method_name(method: &Method) -> &'static str {
    match method {
        Method::Exact => "exact",
        Method::Threshold(_) => "threshold",
        Method::Ssim(_) => "ssim",
        Method::Flip(_) => "flip",
        Method::Envelope(_) => "envelope",
    }
}

fn pixel_count(image: &RgbaImage) -> u64 {
    u64::from(image.width()) * u64::from(image.height())
}

fn size_mismatch(method: &str, actual: &RgbaImage, reference: &RgbaImage) -> Comparison {
    let (aw, ah) = actual.dimensions();
    let (rw, rh) = reference.dimensions();
    let metrics = BTreeMap::from([
        ("actual_width".to_owned(), f64::from(aw)),
        ("actual_height".to_owned(), f64::from(ah)),
        ("reference_width".to_owned(), f64::from(rw)),
        ("reference_height".to_owned(), f64::from(rh)),
    ]);
    Comparison {
        passed: false,
        message: format!(
            "{method}: size mismatch: the actual picture is {aw}x{ah}, the reference is {rw}x{rh}"
        ),
        metrics,
        diff: heat::marked_everywhere(rw, rh),
    }
}

/// Keeps the `K` largest values seen, earliest position first among equals,
/// so that messages are deterministic.
struct TopK<const K: usize, T> {
    items: Vec<(T, usize)>,
}

impl<const K: usize, T: PartialOrd + Copy> TopK<K, T> {
    fn new() -> Self {
        Self {
            items: Vec::with_capacity(K + 1),
        }
    }

    /// Offers `value` at pixel index `index`; indices must be offered in
    /// increasing order for the tie rule to hold.
    #[inline]
    fn offer(&mut self, value: T, index: usize) {
        if self.items.len() == K {
            match self.items.last() {
                Some((smallest, _)) if value > *smallest => {}
                _ => return,
            }
        }
        let at = self
            .items
            .iter()
            .position(|(v, _)| value > *v)
            .unwrap_or(self.items.len());
        self.items.insert(at, (value, index));
        self.items.truncate(K);
    }

    fn into_vec(self) -> Vec<(T, usize)> {
        self.items
    }
}

/// Formats worst pixels as `Δ=91 at (120,44), (121,44), Δ=80 at (300,12)`:
/// the value is repeated only where it changes.
fn format_worst<T: PartialEq + Copy>(
    worst: &[(T, usize)],
    width: u32,
    label: &str,
    value: impl Fn(T) -> String,
) -> String {
    let width = width.max(1) as usize;
    let mut out = String::new();
    let mut last: Option<T> = None;
    for (i, &(v, index)) in worst.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        if last != Some(v) {
            out.push_str(&format!("{label}={} at ", value(v)));
            last = Some(v);
        }
        out.push_str(&format!("({},{})", index % width, index / width));
    }
    out
}

#[cfg(test)]
pub(crate) mod test_images {
    //! Small deterministic pictures for the tests of every method.
    use image::{Rgba, RgbaImage};

    /// A xorshift generator: deterministic noise without a dependency.
    pub struct Noise(u64);

    impl Noise {
        pub fn new(seed: u64) -> Self {
            Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
        }

        pub fn next_u8(&mut self) -> u8 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 32) as u8
        }
    }

    /// Opaque random colours everywhere: every pixel differs from its
    /// neighbours, so a shifted copy cannot match in place.
    pub fn noisy(w: u32, h: u32, seed: u64) -> RgbaImage {
        let mut noise = Noise::new(seed);
        RgbaImage::from_fn(w, h, |_, _| {
            Rgba([noise.next_u8(), noise.next_u8(), noise.next_u8(), 255])
        })
    }

    /// A smooth gradient with a textured disc, a plausible rendered frame.
    pub fn scene(w: u32, h: u32) -> RgbaImage {
        let (cx, cy, r) = (w as f32 / 2.0, h as f32 / 2.0, w.min(h) as f32 / 3.0);
        RgbaImage::from_fn(w, h, |x, y| {
            let (fx, fy) = (x as f32, y as f32);
            if (fx - cx).powi(2) + (fy - cy).powi(2) < r * r {
                let stripe = if (x / 3 + y / 5) % 2 == 0 { 200 } else { 90 };
                Rgba([stripe, 120, 255 - stripe, 255])
            } else {
                Rgba([
                    (x * 255 / w.max(1)) as u8,
                    40,
                    (y * 255 / h.max(1)) as u8,
                    255,
                ])
            }
        })
    }

    pub fn solid(w: u32, h: u32, c: [u8; 4]) -> RgbaImage {
        RgbaImage::from_pixel(w, h, Rgba(c))
    }
}

#[cfg(test)]
mod tests {
    use super::test_images::*;
    use super::*;
    use proptest::prelude::*;

    fn all_methods() -> Vec<Method> {
        vec![
            Method::Exact,
            Method::Threshold(ThresholdParams {
                channel: 0,
                max_failing_pixels: 0,
                allow_shift: true,
                max_shifted_fraction: 0.0,
            }),
            Method::Ssim(SsimParams { min_score: 0.999 }),
            Method::Flip(FlipParams {
                max_mean: 1e-6,
                max_at_percentile: 1e-6,
                percentile: 0.99,
            }),
        ]
    }

    #[test]
    fn size_mismatch_fails_for_every_method_and_names_both_sizes() {
        let actual = solid(256, 256, [0, 0, 0, 255]);
        let reference = solid(512, 300, [0, 0, 0, 255]);
        for method in all_methods() {
            let c = compare(&method, &actual, &reference);
            assert!(!c.passed, "{method:?}");
            assert!(c.message.contains("256x256"), "{}", c.message);
            assert!(c.message.contains("512x300"), "{}", c.message);
            assert_eq!(c.diff.dimensions(), (512, 300));
            assert!(c.diff.pixels().all(|p| p.0 != [0, 0, 0, 255]));
            assert_eq!(c.metrics["actual_width"], 256.0);
            assert_eq!(c.metrics["reference_height"], 300.0);
        }
    }

    #[test]
    fn empty_pictures_do_not_panic() {
        let empty = RgbaImage::new(0, 0);
        for method in all_methods() {
            let c = compare(&method, &empty, &empty);
            assert!(c.passed, "{method:?}: {}", c.message);
        }
        let c = compare(&Method::Exact, &empty, &solid(2, 2, [0; 4]));
        assert!(!c.passed);
    }

    #[test]
    fn differing_pixels_counts_pixels_not_bytes() {
        let a = scene(16, 16);
        let mut b = a.clone();
        b.get_pixel_mut(3, 4).0 = [1, 2, 3, 4];
        b.get_pixel_mut(5, 6).0[3] ^= 1;
        assert_eq!(differing_pixels(&a, &a), 0);
        assert_eq!(differing_pixels(&a, &b), 2);
        assert_eq!(differing_pixels(&a, &scene(8, 40)), 320);
    }

    #[test]
    fn top_k_keeps_largest_and_earliest_among_equals() {
        let mut top = TopK::<3, u8>::new();
        for (i, v) in [5u8, 9, 9, 1, 9, 7].into_iter().enumerate() {
            top.offer(v, i);
        }
        assert_eq!(top.into_vec(), vec![(9, 1), (9, 2), (9, 4)]);
        let mut top = TopK::<3, u8>::new();
        for (i, v) in [5u8, 9, 7, 8].into_iter().enumerate() {
            top.offer(v, i);
        }
        assert_eq!(top.into_vec(), vec![(9, 1), (8, 3), (7, 2)]);
    }

    #[test]
    fn worst_list_repeats_the_value_only_where_it_changes() {
        let s = format_worst(
            &[(91u8, 10 * 3 + 2), (91, 10 * 3 + 3), (80, 7)],
            10,
            "Δ",
            |v| v.to_string(),
        );
        assert_eq!(s, "Δ=91 at (2,3), (3,3), Δ=80 at (7,0)");
    }

    fn small_image() -> impl Strategy<Value = RgbaImage> {
        (1u32..=12, 1u32..=12).prop_flat_map(|(w, h)| {
            proptest::collection::vec(any::<u8>(), (w * h * 4) as usize)
                .prop_map(move |bytes| RgbaImage::from_raw(w, h, bytes).expect("sized"))
        })
    }

    fn same_size_pair() -> impl Strategy<Value = (RgbaImage, RgbaImage)> {
        (1u32..=12, 1u32..=12).prop_flat_map(|(w, h)| {
            let n = (w * h * 4) as usize;
            (
                proptest::collection::vec(any::<u8>(), n),
                proptest::collection::vec(any::<u8>(), n),
            )
                .prop_map(move |(a, b)| {
                    (
                        RgbaImage::from_raw(w, h, a).expect("sized"),
                        RgbaImage::from_raw(w, h, b).expect("sized"),
                    )
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn a_picture_matches_itself_under_every_method(a in small_image()) {
            for method in all_methods() {
                let c = compare(&method, &a, &a);
                prop_assert!(c.passed, "{:?}: {}", method, c.message);
                prop_assert_eq!(c.diff.dimensions(), a.dimensions());
            }
        }

        #[test]
        fn threshold_255_accepts_any_same_size_pair((a, b) in same_size_pair()) {
            let method = Method::Threshold(ThresholdParams {
                channel: 255,
                max_failing_pixels: 0,
                allow_shift: true,
                max_shifted_fraction: 0.0,
            });
            let c = compare(&method, &a, &b);
            prop_assert!(c.passed, "{}", c.message);
            prop_assert_eq!(c.metrics["failing_pixels"], 0.0);
            prop_assert_eq!(c.metrics["shifted_pixels"], 0.0);
        }

        #[test]
        fn differing_pixels_is_symmetric(a in small_image(), b in small_image()) {
            prop_assert_eq!(differing_pixels(&a, &b), differing_pixels(&b, &a));
        }

        #[test]
        fn threshold_failures_are_symmetric_when_shift_is_allowed((a, b) in same_size_pair(), channel in 0u8..=255) {
            // Both directions are checked, so swapping the pictures swaps
            // "missing" and "extra" but keeps the counts.
            let method = Method::Threshold(ThresholdParams {
                channel,
                max_failing_pixels: 0,
                allow_shift: true,
                max_shifted_fraction: 1.0,
            });
            let ab = compare(&method, &a, &b);
            let ba = compare(&method, &b, &a);
            prop_assert_eq!(ab.metrics["failing_pixels"], ba.metrics["failing_pixels"]);
            prop_assert_eq!(ab.metrics["shifted_pixels"], ba.metrics["shifted_pixels"]);
            prop_assert_eq!(ab.metrics["missing_pixels"], ba.metrics["extra_pixels"]);
        }
    }
}
