//! Cameras: an explicit look-at, or one framed from the mesh bounds.
//!
//! Matrices follow Vulkan's clip space: y points down, depth runs 0..1.

use crate::scene::Aabb;
use glam::{Mat4, Vec3};

/// Where the camera is and what it sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Camera {
    LookAt {
        eye: Vec3,
        target: Vec3,
        up: Vec3,
        fov_deg: f32,
    },
    /// Orbit the bounds' centre at `yaw`/`pitch` degrees (yaw 0, pitch 0 looks
    /// down -Z at the front), far enough that the bounding sphere fits `fov`.
    Framed {
        yaw_deg: f32,
        pitch_deg: f32,
        fov_deg: f32,
    },
}

impl Camera {
    /// The default framing of `vkgate render --mesh`.
    pub const FRONT: Camera = Camera::Framed {
        yaw_deg: 0.0,
        pitch_deg: 0.0,
        fov_deg: 40.0,
    };

    /// The view-projection matrix for a `width`×`height` target.
    pub fn view_projection(&self, bounds: &Aabb, width: u32, height: u32) -> Mat4 {
        let (proj, view, _) = self.projection_and_view(bounds, width, height);
        proj * view
    }

    /// The projection's x and y scale (`P[0][0]`, `P[1][1]`), with which a
    /// clip-space position gives the view-space one (the headlight), and
    /// its near and far distance (the coverage pass's depth).
    pub fn projection_params(&self, bounds: &Aabb, width: u32, height: u32) -> [f32; 4] {
        let (proj, _, [near, far]) = self.projection_and_view(bounds, width, height);
        [proj.x_axis.x, proj.y_axis.y, near, far]
    }

    fn projection_and_view(
        &self,
        bounds: &Aabb,
        width: u32,
        height: u32,
    ) -> (Mat4, Mat4, [f32; 2]) {
        let aspect = width as f32 / height.max(1) as f32;
        let (min, max) = (Vec3::from(bounds.min), Vec3::from(bounds.max));
        let centre = (min + max) * 0.5;
        let radius = ((max - min).length() * 0.5).max(1e-6);
        let (eye, target, up, fov_deg) = match *self {
            Camera::LookAt {
                eye,
                target,
                up,
                fov_deg,
            } => (eye, target, up, fov_deg),
            Camera::Framed {
                yaw_deg,
                pitch_deg,
                fov_deg,
            } => {
                // Fit the sphere in the narrower of the two fields of view.
                let half_v = (fov_deg.to_radians() * 0.5).max(1e-3);
                let half_h = (half_v.tan() * aspect).atan();
                let distance = radius / half_v.min(half_h).sin();
                let (yaw, pitch) = (yaw_deg.to_radians(), pitch_deg.to_radians());
                let dir = Vec3::new(
                    yaw.sin() * pitch.cos(),
                    pitch.sin(),
                    yaw.cos() * pitch.cos(),
                );
                (centre + dir * distance, centre, Vec3::Y, fov_deg)
            }
        };
        let distance = (eye - centre).length();
        let near = (distance - radius * 1.5).max(radius * 0.01).max(1e-4);
        let far = distance + radius * 1.5;
        let view = Mat4::look_at_rh(eye, target, up);
        let mut proj = Mat4::perspective_rh(fov_deg.to_radians(), aspect, near, far);
        proj.y_axis.y = -proj.y_axis.y; // Vulkan's y points down.
        (proj, view, [near, far])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framed_camera_keeps_the_bounds_inside_clip_space() {
        let b = Aabb {
            min: [-1.0, -2.0, -0.5],
            max: [3.0, 1.0, 0.5],
        };
        for (w, h) in [(512, 512), (640, 360), (200, 800)] {
            let vp = Camera::FRONT.view_projection(&b, w, h);
            for i in 0..8 {
                let c = Vec3::new(
                    if i & 1 == 0 { b.min[0] } else { b.max[0] },
                    if i & 2 == 0 { b.min[1] } else { b.max[1] },
                    if i & 4 == 0 { b.min[2] } else { b.max[2] },
                );
                let p = vp.project_point3(c);
                assert!(
                    p.x.abs() <= 1.0 && p.y.abs() <= 1.0,
                    "{c} -> {p} at {w}x{h}"
                );
                assert!((0.0..=1.0).contains(&p.z), "{c} depth {p}");
            }
        }
    }

    #[test]
    fn y_points_down() {
        let b = Aabb {
            min: [-1.0; 3],
            max: [1.0; 3],
        };
        let vp = Camera::FRONT.view_projection(&b, 100, 100);
        assert!(vp.project_point3(Vec3::new(0.0, 0.9, 0.0)).y < 0.0);
    }
}
