//! A render's faults, folded once from [`RenderConfig::faults`] into what
//! each step of the frame reads: the plan, the mesh pipeline and its
//! shader flags, the recording, the primary and the submissions. This fold
//! is the only reader of the list, so a fault means the same thing however
//! the list was built, and a step cannot miss one that another step sees.

use crate::mesh_state::{Culling, DepthTest, MeshState};
use crate::render_config::{Fault, SrgbFault};
use crate::render_pass::SyncFault;

/// How a fault strikes a render's submissions and the host's wait.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SubmitFault {
    /// [`Fault::DeviceLostOnSubmit`].
    DeviceLost,
    /// [`Fault::GpuHang`].
    GpuHang,
    /// [`Fault::WaitForever`].
    WaitForever,
}

/// What a render's faults change, by the step that applies it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Faults {
    /// The plan: the poison colour (`dont-care` only) and a dependency
    /// left out.
    pub poison: Option<[u8; 4]>,
    pub sync: Option<SyncFault>,
    /// The mesh pipeline's depth test and culling...
    pub mesh: MeshState,
    /// ...and its fragment shader's fault flags (`pipeline::mesh_flags`).
    pub fragment_flags: u32,
    /// The recording: the middle draw left out, the materials swapped,
    /// the `slow-gpu` fraction redrawn.
    pub drop_middle_draw: bool,
    pub swap_materials: bool,
    pub slow_gpu: Option<f32>,
    /// The primary: the last recording thread's secondary not executed.
    pub drop_last_secondary: bool,
    /// The render's submissions and the host's wait on them.
    pub submit: Option<SubmitFault>,
}

impl Faults {
    /// The faults of `list`, in order: a later one setting the same thing
    /// as an earlier one wins.
    pub(crate) fn of(list: &[Fault]) -> Faults {
        use crate::pipeline::mesh_flags::{DOUBLE_SRGB, FLIP_V, SKIP_SRGB};
        let mut f = Faults::default();
        let (mut flip_v, mut srgb) = (false, None);
        for fault in list {
            match *fault {
                Fault::DontCarePoison(colour) => f.poison = Some(colour),
                Fault::MissingDependency(dependency) => f.sync = Some(dependency),
                Fault::FlipV => flip_v = true,
                Fault::Srgb(how) => srgb = Some(how),
                Fault::DepthOff => f.mesh.depth = DepthTest::Off,
                Fault::DepthReversed => f.mesh.depth = DepthTest::Reversed,
                Fault::CullWrongFace => f.mesh.culling = Culling::BackWrongFrontFace,
                Fault::DropMiddleDraw => f.drop_middle_draw = true,
                Fault::SwapMaterials => f.swap_materials = true,
                Fault::SlowGpu(fraction) => f.slow_gpu = Some(fraction),
                Fault::DropLastSecondary => f.drop_last_secondary = true,
                Fault::DeviceLostOnSubmit => f.submit = Some(SubmitFault::DeviceLost),
                Fault::GpuHang => f.submit = Some(SubmitFault::GpuHang),
                Fault::WaitForever => f.submit = Some(SubmitFault::WaitForever),
            }
        }
        let flip = if flip_v { FLIP_V } else { 0 };
        let encode = match srgb {
            None => 0,
            Some(SrgbFault::SkipEncode) => SKIP_SRGB,
            Some(SrgbFault::EncodeTwice) => DOUBLE_SRGB,
        };
        f.fragment_flags = flip | encode;
        f
    }

    /// The `slow-gpu` redraws' pipeline state: the case's, with
    /// LESS_OR_EQUAL.
    pub(crate) fn redraw_state(&self) -> MeshState {
        MeshState {
            depth: DepthTest::LessOrEqual,
            ..self.mesh
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::mesh_flags::{DOUBLE_SRGB, FLIP_V, SKIP_SRGB};

    #[test]
    fn no_faults_change_nothing() {
        assert_eq!(Faults::of(&[]), Faults::default());
        assert_eq!(Faults::of(&[]).mesh, MeshState::default());
    }

    #[test]
    fn each_fault_strikes_its_step_and_the_later_one_wins() {
        let f = Faults::of(&[
            Fault::FlipV,
            Fault::Srgb(SrgbFault::SkipEncode),
            Fault::DepthOff,
            Fault::SlowGpu(0.25),
            Fault::DeviceLostOnSubmit,
        ]);
        assert_eq!(f.fragment_flags, FLIP_V | SKIP_SRGB);
        assert_eq!(f.mesh.depth, DepthTest::Off);
        assert_eq!(f.slow_gpu, Some(0.25));
        assert_eq!(f.submit, Some(SubmitFault::DeviceLost));
        assert_eq!(f.redraw_state().depth, DepthTest::LessOrEqual);
        let later = Faults::of(&[
            Fault::Srgb(SrgbFault::SkipEncode),
            Fault::Srgb(SrgbFault::EncodeTwice),
            Fault::DepthOff,
            Fault::DepthReversed,
            Fault::CullWrongFace,
            Fault::SlowGpu(0.25),
            Fault::SlowGpu(1.0),
            Fault::GpuHang,
            Fault::WaitForever,
        ]);
        assert_eq!(later.fragment_flags, DOUBLE_SRGB);
        assert_eq!(
            later.mesh,
            MeshState {
                depth: DepthTest::Reversed,
                culling: Culling::BackWrongFrontFace
            }
        );
        assert_eq!(later.redraw_state().culling, Culling::BackWrongFrontFace);
        assert_eq!(later.slow_gpu, Some(1.0));
        assert_eq!(later.submit, Some(SubmitFault::WaitForever));
    }
}
