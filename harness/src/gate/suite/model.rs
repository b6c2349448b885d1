//! The validated model of a suite: fixtures, views, axis values and timing
//! bounds, as the runner consumes them. Everything here has passed the
//! manifest's checks (see `super::raw` for what the file may say).

use serde::Deserialize;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

use crate::gate::compare::Method;
use vkgate_renderer::PassKind;

/// The MSAA sample counts a suite may ask for (Vulkan's 1, 2, 4 and 8; the
/// device decides at run time which of them it offers).
pub const MSAA_LEVELS: [u32; 4] = [1, 2, 4, 8];

/// Most worker threads a case may record with. Well above any CI machine, low
/// enough that a typo (`threads = [400]`) is caught at load time.
pub const MAX_THREADS: u32 = 64;

/// Largest width or height: the Vulkan-guaranteed minimum of
/// `maxFramebufferWidth/Height` is 4096, many devices offer 16384; 8192 keeps
/// a suite's readback images within a few hundred MiB.
pub const MAX_EXTENT: u32 = 8192;

/// A render-target size, written `WxH` in manifests and case names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Resolution {
    pub width: u32,
    pub height: u32,
}

impl fmt::Display for Resolution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

impl FromStr for Resolution {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("invalid resolution `{s}`: expected WxH, e.g. 512x512");
        let (w, h) = s.split_once('x').ok_or_else(bad)?;
        let parse = |v: &str| -> Result<u32, String> {
            // Reject signs and spaces, which u32::from_str partly accepts.
            if v.is_empty() || !v.bytes().all(|b| b.is_ascii_digit()) {
                return Err(bad());
            }
            let n: u32 = v.parse().map_err(|_| bad())?;
            if !(1..=MAX_EXTENT).contains(&n) {
                return Err(format!(
                    "invalid resolution `{s}`: width and height must be between 1 and {MAX_EXTENT}"
                ));
            }
            Ok(n)
        };
        Ok(Resolution {
            width: parse(w)?,
            height: parse(h)?,
        })
    }
}

impl<'de> Deserialize<'de> for Resolution {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// The behaviour a fault fixture injects, so that the runner's crash, hang,
/// flake and mismatch paths are exercised on every run (deqp-runner's mock
/// binary does the same).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// The worker process aborts while rendering.
    Crash,
    /// A host wait on a value nobody signals (the GPU idle): only the
    /// parent's kill timer can end it.
    Hang,
    /// The GPU queue itself is blocked (the submit waits on a timeline value
    /// that is never signalled): the worker's frame wait must give up,
    /// report the timeout, and leave without destroying what the GPU holds.
    GpuHang,
    /// Fails on the first attempt, passes on reruns.
    Flaky,
    /// The renderer reports `VK_ERROR_DEVICE_LOST`.
    DeviceLost,
    /// Renders, then perturbs the picture so that the comparison fails.
    WrongImage,
}

impl FaultKind {
    pub const ALL: [FaultKind; 6] = [
        FaultKind::Crash,
        FaultKind::Hang,
        FaultKind::GpuHang,
        FaultKind::Flaky,
        FaultKind::DeviceLost,
        FaultKind::WrongImage,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Crash => "crash",
            FaultKind::Hang => "hang",
            FaultKind::GpuHang => "gpu-hang",
            FaultKind::Flaky => "flaky",
            FaultKind::DeviceLost => "device-lost",
            FaultKind::WrongImage => "wrong-image",
        }
    }

    /// The fixture name a fault fixture gets when the manifest gives none:
    /// `fault/<kind>`, so that `fault/` selects every injected fault and
    /// `fault/crash` exactly the crash ones.
    pub fn default_fixture_name(self) -> String {
        format!("fault/{}", self.name())
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A draw-heavy workload: `columns × rows` instances of one mesh laid out on
/// a grid, each drawn with `draws_per_instance` draw calls. The draw count is
/// fixed here, not by how the mesh file happens to be chunked, so that timing
/// results stay comparable when a mesh is re-exported.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Absolute path of the mesh file.
    pub mesh: PathBuf,
    pub columns: u32,
    pub rows: u32,
    /// Draw calls per instance (the instance's index range split evenly).
    pub draws_per_instance: u32,
    /// Distance between instance centres, in multiples of the mesh's largest
    /// bounding-box extent (1.0 = touching).
    pub spacing: f32,
}

impl Grid {
    /// Instances drawn per frame.
    pub fn instances(&self) -> u64 {
        u64::from(self.columns) * u64::from(self.rows)
    }

    /// Draw calls per frame (instances × draws per instance).
    pub fn draws(&self) -> u64 {
        self.instances() * u64::from(self.draws_per_instance)
    }
}

/// What a fixture draws.
#[derive(Clone, Debug, PartialEq)]
pub enum FixtureSource {
    /// One mesh file (OBJ, glTF or GLB), absolute path.
    Mesh(PathBuf),
    /// A grid of instances of one mesh (benchmarks).
    Grid(Grid),
    /// An injected fault, optionally drawing a mesh around it (needed by
    /// `flaky` and `wrong-image`, whose passing attempts compare a picture).
    Fault {
        kind: FaultKind,
        mesh: Option<PathBuf>,
    },
}

impl FixtureSource {
    /// `mesh`, `grid` or `fault`: the manifest key that chose the source.
    pub fn kind_name(&self) -> &'static str {
        match self {
            FixtureSource::Mesh(_) => "mesh",
            FixtureSource::Grid(_) => "grid",
            FixtureSource::Fault { .. } => "fault",
        }
    }

    /// The mesh file drawn, if any.
    pub fn mesh(&self) -> Option<&Path> {
        match self {
            FixtureSource::Mesh(p) => Some(p),
            FixtureSource::Grid(g) => Some(&g.mesh),
            FixtureSource::Fault { mesh, .. } => mesh.as_deref(),
        }
    }

    pub fn fault(&self) -> Option<FaultKind> {
        match self {
            FixtureSource::Fault { kind, .. } => Some(*kind),
            _ => None,
        }
    }
}

/// One `[[fixture]]` of a manifest, with its settings resolved against
/// `[defaults]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Fixture {
    pub name: String,
    pub source: FixtureSource,
    /// How much of the mesh is drawn (`detail = "auto"`, a fraction, or
    /// `full`, the default): simplified with meshoptimizer before upload.
    pub detail: vkgate_renderer::scene::detail::Detail,
    pub compare: Arc<Method>,
    pub timeout: Duration,
    /// Line of the manifest where the fixture is defined (1-based), for
    /// messages that point back at it.
    pub line: usize,
}

/// Where the camera looks from.
#[derive(Clone, Debug, PartialEq)]
pub enum Camera {
    /// Framed from the mesh's bounding box: orbit the box centre at `yaw`
    /// (around +Y) and `pitch` (up from the horizon), far enough that the
    /// whole box fits the vertical field of view `fov`. Degrees throughout.
    /// Framing from bounds keeps a view valid when the mesh is rescaled.
    Framed { yaw: f32, pitch: f32, fov: f32 },
    /// An explicit camera, in the mesh's own coordinates; `fov` in degrees.
    LookAt {
        eye: [f32; 3],
        target: [f32; 3],
        up: [f32; 3],
        fov: f32,
    },
}

/// The vertical field of view when a view gives none, in degrees.
pub const DEFAULT_FOV: f32 = 45.0;

/// One `[[fixture.view]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pub name: String,
    pub camera: Camera,
}

/// The name of the view a fixture gets when it lists none.
pub const DEFAULT_VIEW: &str = "front";

/// What a timing bound measures (names as the manifest writes them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Metric {
    /// CPU wall time to record the frame's command buffers, all threads.
    Record,
    /// CPU time of the slowest worker thread's recording.
    RecordThread,
    /// CPU time of `vkQueueSubmit`.
    Submit,
    /// CPU time to read the image back to host memory.
    Readback,
    /// GPU time of the whole frame (timestamps).
    Gpu,
    /// GPU time inside the render pass(es).
    GpuPass,
    /// CPU wall time of the frame, recording to readback.
    Frame,
}

/// Device classes, as `vkgate devices` names them, that a bound applies to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DeviceClass {
    Discrete,
    Integrated,
    Virtual,
    Cpu,
}

impl DeviceClass {
    /// The manifest's word for it.
    pub fn name(self) -> &'static str {
        match self {
            DeviceClass::Discrete => "discrete",
            DeviceClass::Integrated => "integrated",
            DeviceClass::Virtual => "virtual",
            DeviceClass::Cpu => "cpu",
        }
    }
}

/// A subset of case axes; unset axes match anything. In a bound's `of`, the
/// set axes replace the measured case's to name its baseline case.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseSelector {
    pub fixture: Option<String>,
    pub view: Option<String>,
    pub resolution: Option<Resolution>,
    pub threads: Option<u32>,
    pub msaa: Option<u32>,
    pub pass: Option<PassKind>,
}

impl CaseSelector {
    pub fn matches(&self, case: &super::Case) -> bool {
        self.fixture
            .as_ref()
            .is_none_or(|f| *f == case.fixture.name)
            && self.view.as_ref().is_none_or(|v| *v == case.view.name)
            && self.resolution.is_none_or(|r| r == case.resolution())
            && self.threads.is_none_or(|t| t == case.threads)
            && self.msaa.is_none_or(|m| m == case.msaa)
            && self.pass.is_none_or(|p| p == case.pass)
    }

    /// The name of `case` with this selector's axes substituted.
    pub fn substitute(&self, case: &super::Case) -> String {
        super::case_name(
            self.fixture.as_deref().unwrap_or(&case.fixture.name),
            self.view.as_deref().unwrap_or(&case.view.name),
            self.resolution.unwrap_or(case.resolution()),
            self.threads.unwrap_or(case.threads),
            self.msaa.unwrap_or(case.msaa),
            self.pass.unwrap_or(case.pass),
        )
    }
}

/// The limit of a timing bound.
#[derive(Clone, Debug, PartialEq)]
pub enum Limit {
    /// The metric must not exceed this duration (`at_most = "4ms"`).
    Absolute(Duration),
    /// The metric must not exceed `at_most` times the same metric of the
    /// baseline case that `of` names (`at_most = 0.35, of = { threads = 1 }`):
    /// ratios survive a change of machine where absolute times do not.
    Ratio { at_most: f64, of: CaseSelector },
}

/// One `[[bound]]`: a timing expectation. Parsed and checked here; evaluated
/// by the runner after the cases it names have run.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    pub metric: Metric,
    /// Which cases the bound measures.
    pub case: CaseSelector,
    pub limit: Limit,
    /// Evaluate only on hosts with at least this many CPU cores (a thread
    /// scaling bound means nothing on a 2-core runner); otherwise the bound
    /// is reported as not evaluated, never as failed.
    pub min_cores: Option<u32>,
    /// Evaluate only on these device classes; empty = every class.
    pub device_class: Vec<DeviceClass>,
    /// Why the limit is what it is (shown beside a failure).
    pub reason: Option<String>,
    /// Manifest line of the `[[bound]]` (1-based).
    pub line: usize,
}

impl Bound {
    /// For a case the bound measures, the name of the case it is compared
    /// with (ratio bounds), or `None` for absolute bounds.
    pub fn baseline_for(&self, case: &super::Case) -> Option<String> {
        match &self.limit {
            Limit::Absolute(_) => None,
            Limit::Ratio { of, .. } => Some(of.substitute(case)),
        }
    }
}
