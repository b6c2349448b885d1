//! Samplers are honoured: BoxTextured.gltf (as vendored, see
//! fixtures/box/SOURCE.md) asks for MIRRORED_REPEAT in u and CLAMP_TO_EDGE in
//! v, BoxTextured.glb for REPEAT in both; the meshes and the texture are the
//! same. Each face spans one whole period of u (faces at u ∈ [0,1], [1,2] …
//! [5,6]) and v ∈ [0,1]. So:
//!
//! - on faces whose period is even (u ∈ [0,1], [2,3], [4,5]) mirrored repeat
//!   reads the same texel as repeat, and clamp agrees with repeat inside
//!   [0,1]: the pictures agree (away from face edges, where filtering at the
//!   texture border may wrap or clamp);
//! - on faces whose period is odd (u ∈ [1,2], [3,4], [5,6]) mirrored repeat
//!   reads s = 1 − frac(u) where repeat reads frac(u): the pictures differ
//!   wherever the logo differs from its mirror image.
//!
//! Note that "u > 1" alone does not predict a difference: u ∈ [4,5] agrees.
//! The prediction is per pixel, from a CPU rasterisation of the mesh with the
//! renderer's view-projection (perspective-correct u, v at each pixel centre)
//! and the texture's level 0: where the texture is one solid colour around the
//! texel each sampler reads, the picture must show that colour.

use crate::common::{
    assert_no_validation_errors, channel_diff, coverage, diff, load_scene, renderer,
};
use vkgate_renderer::scene::{Texture, Wrap};
use vkgate_renderer::{Camera, RenderConfig};

const SIZE: u32 = 192;
const CLEAR: [u8; 4] = [255, 0, 255, 255];
/// Pixels this close to a projected edge are not predicted: they mix faces,
/// and the filter footprint there reaches the texture border (wrap vs clamp).
const EDGE_PX: f32 = 2.0;
/// Where both samplers read the same texels the pictures must agree. Same
/// texture, filters, mips and coordinates: measured identical on lavapipe
/// (0 of ~4,900 pixels differ at all); 1 allows a driver whose mirrored-repeat arithmetic rounds differently.
const AGREE_TOL: u8 = 1;
/// A solid-colour texel neighbourhood must come out as that colour: the
/// filter averages identical sRGB texels (decode, weight, encode) and every
/// mip level of a solid region is the same colour, except near its rim.
const SOLID_TOL: u8 = 3;

/// Radius in level-0 texels that must be one colour for a prediction, for a
/// pixel whose footprint is `rho` level-0 texels (the larger of |∂(s,t)/∂x|
/// and |∂(s,t)/∂y| scaled by the texture size, from the CPU model's
/// neighbouring pixel centres, as the LOD formula takes it). Trilinear
/// filtering reads levels up to L = ⌈log2 ρ⌉, whose texels are 2^L < 2ρ
/// level-0 texels wide (2×2 box chain); the bilinear footprint there reaches
/// ±1 level-L texel, i.e. < 4ρ level-0 texels; +2 absorbs the shift of odd
/// sizes (211 → 105 → 52 …) and rounding of s·width. (Measured on lavapipe:
/// 3ρ + 2 already passes.)
fn solid_radius(rho: f32) -> i32 {
    (4.0 * rho.max(1.0)).ceil() as i32 + 2
}

/// The colour of level 0 around (s, t) ∈ [0,1]², if every texel within
/// `radius` has it.
fn solid_colour(tex: &Texture, s: f32, t: f32, radius: i32) -> Option<[u8; 4]> {
    let (w, h) = (tex.width as i32, tex.height as i32);
    let cx = (s * w as f32).floor() as i32;
    let cy = (t * h as f32).floor() as i32;
    let texel = |x: i32, y: i32| -> Option<[u8; 4]> {
        if x < 0 || y < 0 || x >= w || y >= h {
            return None; // the neighbourhood leaves the texture: not predicted
        }
        let i = ((y * w + x) * 4) as usize;
        tex.mips[0][i..i + 4].try_into().ok()
    };
    let first = texel(cx, cy)?;
    for dy in -radius..=radius {
        for dx in -radius..=radius {
            if texel(cx + dx, cy + dy)? != first {
                return None;
            }
        }
    }
    Some(first)
}

fn close(a: &image::Rgba<u8>, b: [u8; 4], tol: u8) -> bool {
    channel_diff(a, &image::Rgba(b)) <= tol
}

#[test]
fn wrap_modes_differ_exactly_where_predicted() {
    let mirrored_scene = load_scene("box/glTF/BoxTextured.gltf");
    let repeat_scene = load_scene("box/glTF-Binary/BoxTextured.glb");
    // The premise: same geometry and texels, different samplers.
    assert_eq!(mirrored_scene.groups, repeat_scene.groups, "meshes differ");
    assert_eq!(
        mirrored_scene.textures[0].mips, repeat_scene.textures[0].mips,
        "textures differ"
    );
    let (sm, sr) = (
        mirrored_scene.materials[0].sampler,
        repeat_scene.materials[0].sampler,
    );
    assert_eq!(
        (sm.wrap_u, sm.wrap_v),
        (Wrap::MirroredRepeat, Wrap::ClampToEdge)
    );
    assert_eq!((sr.wrap_u, sr.wrap_v), (Wrap::Repeat, Wrap::Repeat));
    assert_eq!((sm.mag, sm.min, sm.mipmap), (sr.mag, sr.min, sr.mipmap));

    // Sees the front (+z, u ∈ [3,4]: odd), right (+x, u ∈ [4,5]: even) and
    // bottom (−y, u ∈ [0,1]: even) faces.
    let camera = Camera::Framed {
        yaw_deg: 30.0,
        pitch_deg: -25.0,
        fov_deg: 40.0,
    };
    let mut r = renderer();
    let mut render = |scene| {
        let id = r.load(scene).expect("upload");
        let mut cfg = RenderConfig::new(SIZE, SIZE);
        cfg.camera = camera;
        cfg.clear = CLEAR;
        let frame = r.render(id, &cfg).expect("render");
        assert_no_validation_errors(&r, "box render");
        frame.picture().clone()
    };
    let mirrored = render(&mirrored_scene);
    let repeat = render(&repeat_scene);
    let cov = coverage(&repeat_scene, camera, SIZE, SIZE, EDGE_PX);
    let tex = &repeat_scene.textures[0];

    let period = |x, y| -> Option<(i32, [f32; 2])> {
        let hit = cov.hit(x, y).filter(|_| !cov.near_edge(x, y))?;
        Some((hit.uv[0].floor() as i32, hit.uv))
    };
    let mut periods = std::collections::BTreeMap::<i32, usize>::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            if let Some((k, _)) = period(x, y) {
                *periods.entry(k).or_default() += 1;
            }
        }
    }
    let even = |x, y| period(x, y).is_some_and(|(k, _)| k % 2 == 0);
    let odd = |x, y| period(x, y).is_some_and(|(k, _)| k % 2 == 1);

    // Even periods: the pictures agree.
    let agree = diff(&mirrored, &repeat, AGREE_TOL, even);
    assert!(
        agree.selected >= 2000,
        "too few even-period pixels in view ({periods:?} pixels per period)"
    );
    assert_eq!(
        agree.count, 0,
        "even periods of u ({periods:?}): mirrored vs repeat: {agree}"
    );
    // Odd periods: they differ, and on a large share of the face.
    let differ = diff(&mirrored, &repeat, SOLID_TOL, odd);
    assert!(
        differ.selected >= 2000 && differ.count * 10 >= differ.selected,
        "odd periods of u ({periods:?}): mirrored and repeat should differ on \
         ≥ 10 % of the pixels: {differ}"
    );

    // Per pixel, where the texture is solid around the texel each sampler
    // reads, each picture shows that colour: repeat reads frac(u), mirrored
    // 1 − frac(u) on odd periods.
    let mut checked = [0usize; 2];
    let mut wrong = vec![];
    for y in 0..SIZE {
        for x in 0..SIZE {
            let Some((k, [u, v])) = period(x, y) else {
                continue;
            };
            // The footprint from the CPU model's neighbouring pixel centres.
            let uv_at =
                |x: u32, y: u32| (x < SIZE && y < SIZE).then(|| cov.hit(x, y))?.map(|h| h.uv);
            let step = |dx: u32, dy: u32| {
                let (a, b) = (uv_at(x, y)?, uv_at(x + dx, y + dy)?);
                let d = [
                    (b[0] - a[0]) * tex.width as f32,
                    (b[1] - a[1]) * tex.height as f32,
                ];
                Some((d[0] * d[0] + d[1] * d[1]).sqrt())
            };
            let (Some(rx), Some(ry)) = (step(1, 0), step(0, 1)) else {
                continue; // next to the picture's border
            };
            let radius = solid_radius(rx.max(ry));
            let s = u - k as f32;
            let mirrored_s = if k % 2 == 1 { 1.0 - s } else { s };
            let expect_repeat = solid_colour(tex, s, v, radius);
            let expect_mirrored = solid_colour(tex, mirrored_s, v, radius);
            for (pic, expect, which, n) in [
                (&repeat, expect_repeat, "repeat", 0),
                (&mirrored, expect_mirrored, "mirrored", 1),
            ] {
                if let Some(c) = expect {
                    checked[n] += 1;
                    let got = pic.get_pixel(x, y);
                    if !close(got, c, SOLID_TOL) {
                        wrong.push(format!(
                            "({x}, {y}) u {u:.3} v {v:.3}: {which} shows {:?}, texture says {c:?}",
                            got.0
                        ));
                    }
                }
            }
        }
    }
    assert!(
        checked.iter().all(|&n| n >= 2000),
        "too few predicted pixels: {checked:?}"
    );
    assert!(
        wrong.is_empty(),
        "{} of {checked:?} predicted pixels are wrong (tolerance {SOLID_TOL}):\n{}",
        wrong.len(),
        wrong[..wrong.len().min(8)].join("\n")
    );
}
