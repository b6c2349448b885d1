//! MSAA changes only edges: without sample shading the fragment shader runs
//! once per pixel at the pixel centre, so where all samples of a pixel are
//! covered by one triangle the 4× resolve averages four copies of the 1×
//! colour. Only pixels on the silhouette or next to a triangle edge may
//! change.

use crate::common::{
    assert_no_validation_errors, boundary_band, coverage, diff, load_scene, renderer, Diff,
};
use vkgate_renderer::{Camera, RenderConfig, SampleCount};

const SIZE: u32 = 192;
/// Not a colour of the Cesium logo, so that the background is unambiguous.
const CLEAR: [u8; 4] = [255, 0, 255, 255];
/// Distance from a projected triangle edge within which MSAA may change a
/// pixel. Samples lie within ±0.375 px of the centre (standard 4× pattern,
/// √2·0.375 ≈ 0.53 px at most); 1.5 px also absorbs the pixel quads whose
/// derivatives straddle an edge.
const EDGE_PX: f32 = 1.5;
/// Interior pixels: ideally the resolve of four identical sRGB values gives
/// the 1x value back exactly. Measured on lavapipe (192², this view): 6 of
/// ~32,000 interior pixels differ, by exactly 1 in one channel — the 4x
/// pipeline interpolates the UV through a different float path (and the
/// resolve converts sRGB → linear → sRGB), which moves a bilinear sample across
/// a rounding boundary now and then. A wrong sample (a texel off, a wrong mip)
/// changes this texture by tens of levels, so 1 still catches real changes.
const INTERIOR_TOL: u8 = 1;

/// Interior pixels (not silhouette, not near an edge) that differ by more
/// than `INTERIOR_TOL`, and silhouette pixels that differ at all.
fn compare(pic1: &image::RgbaImage, pic4: &image::RgbaImage, near_edge: &[bool]) -> (Diff, Diff) {
    let bg: Vec<bool> = pic1.pixels().map(|p| p.0 == CLEAR).collect();
    let band = boundary_band(SIZE, SIZE, &bg);
    let idx = |x: u32, y: u32| (y * SIZE + x) as usize;
    let interior = diff(pic4, pic1, INTERIOR_TOL, |x, y| {
        !band[idx(x, y)] && !near_edge[idx(x, y)]
    });
    let silhouette = diff(pic4, pic1, 0, |x, y| band[idx(x, y)]);
    (interior, silhouette)
}

#[test]
fn msaa_changes_only_edges_of_the_box() {
    let mut r = renderer();
    let scene = load_scene("box/glTF-Binary/BoxTextured.glb");
    let id = r.load(&scene).expect("upload");
    let camera = Camera::Framed {
        yaw_deg: 30.0,
        pitch_deg: 20.0,
        fov_deg: 40.0,
    };
    let render = |r: &mut vkgate_renderer::Renderer, samples: SampleCount| {
        let mut cfg = RenderConfig::new(SIZE, SIZE);
        cfg.samples = samples;
        cfg.camera = camera;
        cfg.clear = CLEAR;
        let frame = r
            .render(id, &cfg)
            .unwrap_or_else(|e| panic!("x{samples}: {e}"));
        assert_no_validation_errors(r, &format!("box x{samples}"));
        frame.picture().clone()
    };
    let (pic1, pic4) = (
        render(&mut r, SampleCount::X1),
        render(&mut r, SampleCount::X4),
    );
    let cov = coverage(&scene, camera, SIZE, SIZE, EDGE_PX);
    // The CPU model and the GPU agree on what is box and what is background
    // away from the edges (else the regions below mean nothing).
    let mut disagree = vec![];
    for (x, y, p) in pic1.enumerate_pixels() {
        if !cov.near_edge(x, y) && (p.0 == CLEAR) == cov.hit(x, y).is_some() {
            disagree.push((x, y));
        }
    }
    assert!(
        disagree.is_empty(),
        "CPU coverage and the 1x picture disagree on {} pixels, e.g. {:?}",
        disagree.len(),
        &disagree[..disagree.len().min(8)]
    );
    let (interior, silhouette) = compare(&pic1, &pic4, &cov.near_edge);
    assert!(
        interior.selected > (SIZE * SIZE / 8) as usize,
        "too few interior pixels to test: {interior}"
    );
    assert_eq!(
        interior.count, 0,
        "4x vs 1x away from edges (tolerance {INTERIOR_TOL}): {interior}"
    );
    assert!(
        silhouette.count >= 50,
        "4x and 1x should differ on the silhouette: {silhouette}"
    );
}

#[test]
fn msaa_changes_the_mask() {
    let mut r = renderer();
    let id = r.load(&load_scene("mask/mask.gltf")).expect("upload");
    let mut pics = vec![];
    for samples in [SampleCount::X1, SampleCount::X4] {
        let mut cfg = RenderConfig::new(128, 128);
        cfg.samples = samples;
        cfg.threads = 2;
        let frame = r
            .render(id, &cfg)
            .unwrap_or_else(|e| panic!("x{samples}: {e}"));
        assert_no_validation_errors(&r, &format!("mask x{samples}"));
        pics.push(frame.picture().clone());
    }
    let d = diff(&pics[1], &pics[0], 0, |_, _| true);
    assert!(d.count > 0, "mask: 4x is identical to 1x: {d}");
}
