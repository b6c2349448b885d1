//! The mask as OBJ and as glTF renders the same picture, within a small
//! stated tolerance. The files hold the same triangles, UVs (OBJ with V
//! flipped, which the loader undoes) and texture; they differ in
//! - precision (the `TOL` of 1 on most pixels): OBJ writes positions and UVs as decimal text (6 digits), glTF
//!   as float32, so a UV moves by up to ~5e-7, which on a 1024² texture is
//!   5e-4 texel — enough to move a bilinear result across a rounding boundary
//!   (±1) now and then, and to move a pixel centre across a triangle edge on
//!   the silhouette now and then;
//! - samplers: OBJ gets the stated default (linear, mipmapped, repeat), the
//!   glTF asks for linear/linear-mipmap-linear, clamp-to-edge. The UVs lie
//!   inside [0,1], so only filtering within half a texel of the texture
//!   border could differ (none of the mask's atlas touches it in practice).

use crate::common::{assert_no_validation_errors, diff, load_scene, renderer};
use vkgate_renderer::{Camera, RenderConfig};

const SIZE: u32 = 192;
/// Channel difference allowed on almost every pixel (UV precision, above).
const TOL: u8 = 1;
/// Share of pixels allowed beyond `TOL`. At 192² the 100k-triangle mask puts
/// several triangles in a pixel, so a position that moved by float rounding
/// can hand a pixel centre (or an MSAA sample) to the neighbouring triangle;
/// across a UV seam of the atlas that one reads unrelated texels, so these
/// pixels differ by more than rounding (up to 13 measured), in the interior
/// as well as on the silhouette. Measured on lavapipe (x4, 192²): 0.09 % of
/// the pixels from the front (34 of 36,864), 0.07 % from the side; 0.2 %
/// allows twice that, and a real change (a flipped V, a wrong sampler, a
/// lost group) moves far more pixels.
const MAX_OUTLIERS: f64 = 0.002;

#[test]
fn obj_and_gltf_masks_render_alike() {
    let obj = load_scene("mask/mask.obj");
    let gltf = load_scene("mask/mask.gltf");
    assert_eq!(obj.triangle_count(), gltf.triangle_count());
    for c in 0..3 {
        for (a, b) in [
            (obj.bounds.min[c], gltf.bounds.min[c]),
            (obj.bounds.max[c], gltf.bounds.max[c]),
        ] {
            assert!(
                (a - b).abs() <= 1e-4 * (1.0 + a.abs()),
                "bounds differ: {:?} vs {:?}",
                obj.bounds,
                gltf.bounds
            );
        }
    }
    let mut r = renderer();
    let mut pics = vec![];
    for (name, scene) in [("obj", &obj), ("gltf", &gltf)] {
        let id = r.load(scene).expect("upload");
        let mut pair = vec![];
        for camera in [
            Camera::FRONT,
            Camera::Framed {
                yaw_deg: -35.0,
                pitch_deg: 15.0,
                fov_deg: 40.0,
            },
        ] {
            let mut cfg = RenderConfig::new(SIZE, SIZE);
            cfg.camera = camera;
            cfg.samples = vkgate_renderer::SampleCount::X4;
            cfg.threads = 2;
            let frame = r.render(id, &cfg).expect("render");
            assert_no_validation_errors(&r, name);
            pair.push(frame.picture().clone());
        }
        pics.push(pair);
    }
    for (view, (o, g)) in pics[0].iter().zip(&pics[1]).enumerate() {
        let d = diff(o, g, TOL, |_, _| true);
        let allowed = (d.selected as f64 * MAX_OUTLIERS).floor() as usize;
        assert!(
            d.count <= allowed,
            "view {view}: OBJ vs glTF beyond {TOL}: {d} (allowed {allowed})"
        );
    }
}
