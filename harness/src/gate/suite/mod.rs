//! Suite manifests (`fixtures/*.toml`) and their expansion into cases.
//!
//! A manifest names fixtures (what to draw), their views (where from), the
//! axes to sweep (resolution, worker threads, MSAA, render-pass
//! configuration), how to compare pictures and how long a case may take, and
//! optional timing bounds. Loading checks everything that can be checked
//! without a Vulkan device or parsing a mesh (mesh files must exist), so that
//! `vkgate list` catches a bad manifest before a run starts.
//!
//! # Manifest format
//!
//! ```toml
//! description = "what the suite is for"   # optional
//!
//! [defaults]                     # every key optional; fixtures may override each
//! timeout = "60s"                # humantime; built-in default 60s
//! threads = [1, 2, 4, 8]         # 1..=64; built-in default [1]
//! msaa = [1, 4]                  # 1, 2, 4 or 8; built-in default [1]
//! passes = "all"                 # or a list of names; built-in default ["tiled"]
//! resolutions = ["256x256"]      # WxH, 1..=8192; built-in default ["256x256"]
//! compare = { method = "threshold", channel = 2, max_failing_pixels = 16 }
//!
//! [[fixture]]
//! name = "mask"                  # [A-Za-z0-9_-] segments joined by '/'
//! mesh = "mask/mask.gltf"        # relative to the manifest's folder
//! resolutions = ["384x384"]      # per-fixture override of any axis
//! detail = "full"                # or "auto" (about one triangle per covered
//!                                # sample) or a fraction in (0, 1]; mesh
//!                                # fixtures only, simplified with meshoptimizer
//! [[fixture.view]]               # optional: default one view "front", framed yaw 0 pitch 0
//! name = "front"
//! framed = { yaw = 0.0, pitch = 10.0 }      # degrees; optional fov (default 45)
//! # or: look_at = { eye = [0, 1, 3], target = [0, 0, 0], up = [0, 1, 0], fov = 45 }
//!
//! [[fixture]]                    # a draw-heavy grid (benchmarks)
//! name = "grid"
//! grid = { mesh = "box/BoxTextured.gltf", columns = 100, rows = 100, draws_per_instance = 1, spacing = 1.25 }
//!
//! [[fixture]]                    # an injected fault; named fault/<kind> unless named
//! fault = "crash"                # crash | hang | flaky | device-lost | wrong-image
//! mesh = "box/BoxTextured.gltf"  # optional
//!
//! [[bound]]                      # timing bound, evaluated by the runner
//! metric = "record"              # record | record-thread | submit | readback | gpu | gpu-pass | frame
//! case = { fixture = "grid", threads = 4 }
//! at_most = 0.35                 # a ratio of the `of` case's metric ...
//! of = { threads = 1 }           # ... the same case with these axes replaced
//! # or: at_most = "4ms"          # an absolute limit (no `of`)
//! min_cores = 4
//! device_class = ["discrete", "integrated"]
//! reason = "why this limit"
//! ```
//!
//! Fault fixtures are named `fault/<kind>` (or `fault/<kind>/<more>`), and no
//! other fixture may start with `fault/`: `--skip fault/` drops every
//! injected fault and the filter `fault/crash` selects exactly the crashing
//! ones.
//!
//! # Cases
//!
//! Case names are `<fixture>/<view>/<W>x<H>/threads-<n>/msaa-<m>/pass-<p>`,
//! in manifest order of fixtures and views, then resolution, threads, MSAA
//! and pass in list order. Names use only `[A-Za-z0-9_/-]`, so that a name is
//! also a regular expression matching only itself (expectations files rely on
//! that) and never needs quoting in a shell or a CSV.

mod error;
mod filter;
pub mod model;
mod raw;

#[cfg(test)]
mod tests;

pub use error::{ManifestError, ManifestErrorKind};
pub use filter::{Filter, FilterError, Shard, ShardError, ShardMode};
pub use model::{
    Bound, Camera, CaseSelector, DeviceClass, FaultKind, Fixture, FixtureSource, Grid, Limit,
    Metric, Resolution, View, DEFAULT_FOV, DEFAULT_VIEW, MAX_EXTENT, MAX_THREADS, MSAA_LEVELS,
};
pub use raw::parse_duration;

use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use crate::gate::compare::Method;
use error::ErrorSite;
use raw::{BoundValue, RawBound, RawFixture, RawManifest, RawSelector, RawView};
use toml::Spanned;
use vkgate_renderer::PassKind;

/// The timeout of a case when the manifest gives none.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(60);

/// The default suite that a bare `vkgate run` runs.
pub const DEFAULT_SUITE: &str = "fixtures/default.toml";

/// The most cases a manifest may expand to: far beyond any real suite
/// (the default has 448), and still a few hundred MB of case list.
pub const MAX_CASES: usize = 1_000_000;

/// One point of the suite's matrix: what the runner renders and compares.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// `<fixture>/<view>/<W>x<H>/threads-<n>/msaa-<m>/pass-<p>`.
    pub name: String,
    pub fixture: Arc<Fixture>,
    pub view: Arc<View>,
    pub width: u32,
    pub height: u32,
    pub threads: u32,
    pub msaa: u32,
    pub pass: PassKind,
    /// The fixture's comparison method (shared with it).
    pub compare: Arc<Method>,
    pub timeout: Duration,
}

impl Case {
    pub fn resolution(&self) -> Resolution {
        Resolution {
            width: self.width,
            height: self.height,
        }
    }

    /// The reference image, relative to the reference root:
    /// `<fixture>/<view>/<W>x<H>/msaa-<n>.png`, or `msaa-<n>-post.png` for
    /// the post-processed picture of `two-pass` and `subpass`. Threads and
    /// the pass configuration do not change the picture, so they share it.
    pub fn reference_path(&self) -> PathBuf {
        let post = if self.pass.is_post() { "-post" } else { "" };
        let mut p = PathBuf::new();
        for seg in self.fixture.name.split('/') {
            p.push(seg);
        }
        p.push(&self.view.name);
        p.push(self.resolution().to_string());
        p.push(format!("msaa-{}{post}.png", self.msaa));
        p
    }

    /// Whether bless takes this case's picture for its reference file: one
    /// thread and the canonical pass (`tiled`, or `two-pass` for the
    /// post-processed picture). Exactly one case per reference file is
    /// canonical when the suite sweeps threads 1 and the canonical pass.
    pub fn is_canonical(&self) -> bool {
        self.threads == 1 && self.pass == self.pass.canonical()
    }

    /// The case's axes as the results record them.
    pub fn key(&self) -> vkgate_schema::CaseKey {
        vkgate_schema::CaseKey::new(
            self.fixture.name.as_str(),
            self.view.name.as_str(),
            [self.width, self.height],
            self.threads,
            self.msaa,
            self.pass.to_string(),
        )
    }
}

/// The stable name of a case.
pub fn case_name(
    fixture: &str,
    view: &str,
    resolution: Resolution,
    threads: u32,
    msaa: u32,
    pass: PassKind,
) -> String {
    format!("{fixture}/{view}/{resolution}/threads-{threads}/msaa-{msaa}/pass-{pass}")
}

/// What loading checks beyond the manifest itself.
#[derive(Clone, Copy, Debug)]
pub struct LoadOptions {
    /// Check that every mesh file exists. On by default; tools that only
    /// look at a manifest's shape (and tests of shipped manifests whose
    /// meshes live elsewhere) turn it off.
    pub check_meshes: bool,
    /// The most cases the manifest may expand to (`--max-cases`).
    pub max_cases: usize,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            check_meshes: true,
            max_cases: MAX_CASES,
        }
    }
}

/// A loaded, validated suite and its expanded cases.
#[derive(Clone, Debug)]
pub struct Suite {
    /// The manifest file, as given.
    pub path: PathBuf,
    pub description: Option<String>,
    pub fixtures: Vec<Arc<Fixture>>,
    pub bounds: Vec<Bound>,
    cases: Vec<Case>,
}

impl Suite {
    /// Reads and validates a manifest, checking that its meshes exist.
    pub fn load(path: &Path) -> Result<Suite, ManifestError> {
        Self::load_with(path, LoadOptions::default())
    }

    pub fn load_with(path: &Path, options: LoadOptions) -> Result<Suite, ManifestError> {
        let src = std::fs::read_to_string(path).map_err(|e| ManifestError {
            path: path.to_path_buf(),
            line: None,
            column: None,
            kind: ManifestErrorKind::Read(e),
        })?;
        Self::parse(&src, path, options)
    }

    /// Validates manifest text; `path` names it in messages and its folder
    /// is where relative mesh paths start.
    pub fn parse(src: &str, path: &Path, options: LoadOptions) -> Result<Suite, ManifestError> {
        let site = ErrorSite::new(path, src);
        let manifest: RawManifest = toml::from_str(src)
            .map_err(|e| site.at(e.span(), ManifestErrorKind::Toml(e.message().to_string())))?;
        let base = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        Builder {
            site: &site,
            base: &base,
            options,
        }
        .build(manifest)
    }

    /// A device family's absolute timing bounds
    /// (`ci/expectations/<device>/bounds.toml`): `[[bound]]` tables as in a
    /// manifest, with absolute limits only. One file serves every suite, so a
    /// bound that matches no case of this suite is left out, not an error.
    pub fn device_bounds(&self, src: &str, path: &Path) -> Result<Vec<Bound>, ManifestError> {
        let site = ErrorSite::new(path, src);
        let raw: raw::RawDeviceBounds = toml::from_str(src)
            .map_err(|e| site.at(e.span(), ManifestErrorKind::Toml(e.message().to_string())))?;
        let builder = Builder {
            site: &site,
            base: Path::new("."),
            options: LoadOptions {
                check_meshes: false,
                ..LoadOptions::default()
            },
        };
        let names: HashSet<String> = self.cases.iter().map(|c| c.name.clone()).collect();
        let mut out = vec![];
        for b in &raw.bounds {
            if !matches!(b.get_ref().at_most.get_ref(), raw::BoundValue::Duration(_)) {
                return Err(site.at(
                    Some(b.get_ref().at_most.span()),
                    ManifestErrorKind::Invalid(
                        "a device's bounds are absolute (`at_most = \"4ms\"`); ratios between cases belong in the suite".into(),
                    ),
                ));
            }
            let sel = selector(&b.get_ref().case);
            if self.cases.iter().any(|c| sel.matches(c)) {
                out.push(builder.bound(b, &self.cases, &names)?);
            }
        }
        Ok(out)
    }

    /// Every case, in the stable order.
    pub fn cases(&self) -> &[Case] {
        &self.cases
    }

    /// The case of that exact name.
    pub fn case(&self, name: &str) -> Option<&Case> {
        self.cases.iter().find(|c| c.name == name)
    }

    /// The cases a run executes: filtered, then sharded.
    pub fn select(&self, filter: &Filter, shard: Option<Shard>) -> Vec<&Case> {
        let filtered: Vec<&Case> = self
            .cases
            .iter()
            .filter(|c| filter.matches(&c.name))
            .collect();
        match shard {
            Some(s) => s.select(filtered, |c| &c.name),
            None => filtered,
        }
    }
}

struct Builder<'a> {
    site: &'a ErrorSite<'a>,
    base: &'a Path,
    options: LoadOptions,
}

/// The axis values a fixture sweeps, after defaults.
struct Axes {
    threads: Vec<u32>,
    msaa: Vec<u32>,
    passes: Vec<PassKind>,
    resolutions: Vec<Resolution>,
}

type Result<T, E = ManifestError> = std::result::Result<T, E>;

impl Builder<'_> {
    fn err(&self, span: Option<Range<usize>>, kind: ManifestErrorKind) -> ManifestError {
        self.site.at(span, kind)
    }

    fn build(&self, m: RawManifest) -> Result<Suite> {
        if m.fixtures.is_empty() {
            return Err(self.err(None, ManifestErrorKind::NoFixtures));
        }
        let d = &m.defaults;
        let mut fixtures = Vec::new();
        let mut cases = Vec::new();
        let mut fixture_lines: HashMap<String, usize> = HashMap::new();
        let mut case_names = HashSet::new();

        for spanned in &m.fixtures {
            let span = spanned.span();
            let f = spanned.get_ref();
            let line = self.site.line_of(&span);
            let (name, name_span) = self.fixture_name(f, &span)?;
            if let Some(&first_line) = fixture_lines.get(&name) {
                return Err(self.err(
                    Some(name_span),
                    ManifestErrorKind::DuplicateFixture { name, first_line },
                ));
            }
            fixture_lines.insert(name.clone(), line);

            let source = self.source(f, &name, &span)?;
            let compare = f
                .compare
                .clone()
                .or_else(|| d.compare.clone())
                .ok_or_else(|| {
                    self.err(
                        Some(span.clone()),
                        ManifestErrorKind::NoCompare(name.clone()),
                    )
                })?;
            let timeout = f.timeout.or(d.timeout).map_or(DEFAULT_TIMEOUT, |t| t.0);
            let axes = Axes {
                threads: pick(&f.threads, &d.threads, vec![1], |t| t.0),
                msaa: pick(&f.msaa, &d.msaa, vec![1], |m| m.0),
                passes: f
                    .passes
                    .as_ref()
                    .or(d.passes.as_ref())
                    .map_or(vec![PassKind::Tiled], |p| p.0.clone()),
                resolutions: pick(
                    &f.resolutions,
                    &d.resolutions,
                    vec![Resolution {
                        width: 256,
                        height: 256,
                    }],
                    |r| *r,
                ),
            };
            let views = self.views(&f.views, &name)?;
            // Counted before anything is allocated: a few lines of axes can
            // expand to billions of cases.
            let adds = [
                views.len(),
                axes.resolutions.len(),
                axes.threads.len(),
                axes.msaa.len(),
                axes.passes.len(),
            ]
            .iter()
            .fold(1u128, |n, &k| n.saturating_mul(k as u128));
            let cap = self.options.max_cases;
            if cases.len() as u128 + adds > cap as u128 {
                return Err(self.err(
                    Some(span.clone()),
                    ManifestErrorKind::TooManyCases {
                        limit: cap,
                        fixture: name.clone(),
                        adds: u64::try_from(adds).unwrap_or(u64::MAX),
                    },
                ));
            }
            let detail = self.detail(f, &source)?;
            let fixture = Arc::new(Fixture {
                name,
                source,
                detail,
                compare: Arc::new(compare),
                timeout,
                line,
            });

            for view in &views {
                for &resolution in &axes.resolutions {
                    for &threads in &axes.threads {
                        for &msaa in &axes.msaa {
                            for &pass in &axes.passes {
                                let name = case_name(
                                    &fixture.name,
                                    &view.name,
                                    resolution,
                                    threads,
                                    msaa,
                                    pass,
                                );
                                // Unreachable with distinct names and axis
                                // values, kept as the last line of defence:
                                // two cases with one name would share results.
                                if !case_names.insert(name.clone()) {
                                    return Err(self.err(
                                        Some(span.clone()),
                                        ManifestErrorKind::DuplicateCase(name),
                                    ));
                                }
                                cases.push(Case {
                                    name,
                                    fixture: Arc::clone(&fixture),
                                    view: Arc::clone(view),
                                    width: resolution.width,
                                    height: resolution.height,
                                    threads,
                                    msaa,
                                    pass,
                                    compare: Arc::clone(&fixture.compare),
                                    timeout,
                                });
                            }
                        }
                    }
                }
            }
            fixtures.push(fixture);
        }

        let bounds = m
            .bounds
            .iter()
            .map(|b| self.bound(b, &cases, &case_names))
            .collect::<Result<Vec<_>>>()?;

        Ok(Suite {
            path: self.site.path.to_path_buf(),
            description: m.description,
            fixtures,
            bounds,
            cases,
        })
    }

    fn fixture_name(&self, f: &RawFixture, span: &Range<usize>) -> Result<(String, Range<usize>)> {
        let bad = |name: &str, span: Range<usize>, why| {
            self.err(
                Some(span),
                ManifestErrorKind::BadName {
                    what: "fixture",
                    name: name.to_string(),
                    why,
                },
            )
        };
        let (name, name_span) = match (&f.name, &f.fault) {
            (Some(n), _) => (n.get_ref().clone(), n.span()),
            (None, Some(kind)) => (kind.get_ref().default_fixture_name(), kind.span()),
            (None, None) => {
                return Err(self.err(
                    Some(span.clone()),
                    ManifestErrorKind::Invalid("fixture has no `name`".into()),
                ))
            }
        };
        if let Some(why) = name_problem(&name, true) {
            return Err(bad(&name, name_span, why));
        }
        match f.fault.as_ref().map(|k| *k.get_ref()) {
            Some(kind) => {
                let prefix = kind.default_fixture_name();
                let ok = name == prefix
                    || name
                        .strip_prefix(&prefix)
                        .is_some_and(|rest| rest.starts_with('/'));
                if !ok {
                    return Err(bad(
                        &name,
                        name_span,
                        "a fault fixture is named `fault/<kind>` or `fault/<kind>/<more>`, so that the kind is a clean filter prefix",
                    ));
                }
            }
            None if name == "fault" || name.starts_with("fault/") => {
                return Err(bad(
                    &name,
                    name_span,
                    "names under `fault/` are reserved for fault fixtures",
                ));
            }
            None => {}
        }
        Ok((name, name_span))
    }

    fn mesh_path(&self, given: &Spanned<String>) -> Result<PathBuf> {
        let text = given.get_ref();
        let lower = text.to_ascii_lowercase();
        if ![".obj", ".gltf", ".glb"].iter().any(|e| lower.ends_with(e)) {
            return Err(self.err(
                Some(given.span()),
                ManifestErrorKind::MeshFormat(text.clone()),
            ));
        }
        let joined = self.base.join(text);
        let resolved = std::path::absolute(&joined).unwrap_or(joined);
        if self.options.check_meshes && !resolved.is_file() {
            return Err(self.err(
                Some(given.span()),
                ManifestErrorKind::MissingMesh {
                    given: text.clone(),
                    resolved,
                },
            ));
        }
        Ok(resolved)
    }

    /// A fixture's `detail`: only a mesh fixture's mesh can be simplified.
    fn detail(
        &self,
        f: &RawFixture,
        source: &FixtureSource,
    ) -> Result<vkgate_renderer::scene::detail::Detail> {
        let Some(d) = &f.detail else {
            return Ok(Default::default());
        };
        let invalid = |msg: String| self.err(Some(d.span()), ManifestErrorKind::Invalid(msg));
        if !matches!(source, FixtureSource::Mesh(_)) {
            return Err(invalid(
                "detail applies to mesh fixtures only (not grids or faults)".into(),
            ));
        }
        d.get_ref().parse().map_err(invalid)
    }

    fn source(&self, f: &RawFixture, name: &str, span: &Range<usize>) -> Result<FixtureSource> {
        let quoted = format!("`{name}`");
        match (&f.fault, &f.grid, &f.mesh) {
            (Some(_), Some(_), _) => Err(self.err(
                Some(span.clone()),
                ManifestErrorKind::FaultGrid(name.to_string()),
            )),
            (Some(kind), None, mesh) => Ok(FixtureSource::Fault {
                kind: *kind.get_ref(),
                mesh: mesh.as_ref().map(|m| self.mesh_path(m)).transpose()?,
            }),
            (None, Some(_), Some(mesh)) => {
                Err(self.err(Some(mesh.span()), ManifestErrorKind::MeshAndGrid(quoted)))
            }
            (None, Some(grid), None) => {
                let g = grid.get_ref();
                let invalid =
                    |msg: String| Err(self.err(Some(grid.span()), ManifestErrorKind::Invalid(msg)));
                const MAX_SIDE: u32 = 1000;
                const MAX_DRAWS: u64 = 1_000_000;
                if !(1..=MAX_SIDE).contains(&g.columns) || !(1..=MAX_SIDE).contains(&g.rows) {
                    return invalid(format!(
                        "grid columns and rows must be between 1 and {MAX_SIDE}, got {}x{}",
                        g.columns, g.rows
                    ));
                }
                let draws_per_instance = g.draws_per_instance.unwrap_or(1);
                if !(1..=64).contains(&draws_per_instance) {
                    return invalid(format!(
                        "grid draws_per_instance must be between 1 and 64, got {draws_per_instance}"
                    ));
                }
                let spacing = g.spacing.unwrap_or(1.25);
                if !(spacing.is_finite() && spacing > 0.0) {
                    return invalid(format!("grid spacing must be positive, got {spacing}"));
                }
                let grid = Grid {
                    mesh: self.mesh_path(&g.mesh)?,
                    columns: g.columns,
                    rows: g.rows,
                    draws_per_instance,
                    spacing,
                };
                if grid.draws() > MAX_DRAWS {
                    return invalid(format!(
                        "grid draws {} calls per frame, more than the {MAX_DRAWS} a suite may ask for",
                        grid.draws()
                    ));
                }
                Ok(FixtureSource::Grid(grid))
            }
            (None, None, Some(mesh)) => Ok(FixtureSource::Mesh(self.mesh_path(mesh)?)),
            (None, None, None) => {
                Err(self.err(Some(span.clone()), ManifestErrorKind::NoSource(quoted)))
            }
        }
    }

    fn views(&self, raw: &[Spanned<RawView>], fixture: &str) -> Result<Vec<Arc<View>>> {
        if raw.is_empty() {
            return Ok(vec![Arc::new(View {
                name: DEFAULT_VIEW.to_string(),
                camera: Camera::Framed {
                    yaw: 0.0,
                    pitch: 0.0,
                    fov: DEFAULT_FOV,
                },
            })]);
        }
        let mut lines: HashMap<&str, usize> = HashMap::new();
        let mut out = Vec::new();
        for v in raw {
            let rv = v.get_ref();
            let name = rv.name.get_ref();
            if let Some(why) = name_problem(name, false) {
                return Err(self.err(
                    Some(rv.name.span()),
                    ManifestErrorKind::BadName {
                        what: "view",
                        name: name.clone(),
                        why,
                    },
                ));
            }
            if let Some(&first_line) = lines.get(name.as_str()) {
                return Err(self.err(
                    Some(rv.name.span()),
                    ManifestErrorKind::DuplicateView {
                        fixture: fixture.to_string(),
                        name: name.clone(),
                        first_line,
                    },
                ));
            }
            lines.insert(name, self.site.line_of(&rv.name.span()));
            let camera = self
                .camera(rv)
                .map_err(|kind| self.err(Some(v.span()), kind))?;
            out.push(Arc::new(View {
                name: name.clone(),
                camera,
            }));
        }
        Ok(out)
    }

    fn camera(&self, v: &RawView) -> Result<Camera, ManifestErrorKind> {
        let invalid =
            |m: String| ManifestErrorKind::Invalid(format!("view `{}`: {m}", v.name.get_ref()));
        let check_fov = |fov: Option<f32>| {
            let fov = fov.unwrap_or(DEFAULT_FOV);
            if fov.is_finite() && fov > 0.0 && fov < 180.0 {
                Ok(fov)
            } else {
                Err(invalid(format!(
                    "fov must be between 0 and 180 degrees, got {fov}"
                )))
            }
        };
        match (&v.framed, &v.look_at) {
            (Some(f), None) => {
                if !f.yaw.is_finite() || !f.pitch.is_finite() || f.pitch.abs() >= 90.0 {
                    return Err(invalid(format!(
                        "framed pitch must be strictly between -90 and 90 degrees and yaw finite, got yaw {} pitch {}",
                        f.yaw, f.pitch
                    )));
                }
                Ok(Camera::Framed {
                    yaw: f.yaw,
                    pitch: f.pitch,
                    fov: check_fov(f.fov)?,
                })
            }
            (None, Some(l)) => {
                let up = l.up.unwrap_or([0.0, 1.0, 0.0]);
                let dir = [
                    l.target[0] - l.eye[0],
                    l.target[1] - l.eye[1],
                    l.target[2] - l.eye[2],
                ];
                let cross = [
                    dir[1] * up[2] - dir[2] * up[1],
                    dir[2] * up[0] - dir[0] * up[2],
                    dir[0] * up[1] - dir[1] * up[0],
                ];
                let all_finite = l
                    .eye
                    .iter()
                    .chain(&l.target)
                    .chain(&up)
                    .all(|x| x.is_finite());
                if !all_finite || cross.iter().all(|&c| c.abs() < 1e-6) {
                    return Err(invalid(
                        "look_at needs eye != target and an up vector not parallel to the view direction"
                            .into(),
                    ));
                }
                Ok(Camera::LookAt {
                    eye: l.eye,
                    target: l.target,
                    up,
                    fov: check_fov(l.fov)?,
                })
            }
            _ => Err(ManifestErrorKind::Camera(v.name.get_ref().clone())),
        }
    }

    fn bound(
        &self,
        b: &Spanned<RawBound>,
        cases: &[Case],
        names: &HashSet<String>,
    ) -> Result<Bound> {
        let span = b.span();
        let rb = b.get_ref();
        let invalid = |m: String| self.err(Some(span.clone()), ManifestErrorKind::Invalid(m));
        let case = selector(&rb.case);
        let limit = match (rb.at_most.get_ref(), &rb.of) {
            (BoundValue::Ratio(r), Some(of)) => Limit::Ratio {
                at_most: *r,
                of: selector(of),
            },
            (BoundValue::Ratio(_), None) => {
                return Err(self.err(
                    Some(rb.at_most.span()),
                    ManifestErrorKind::Invalid(
                        "a ratio `at_most` needs `of = { .. }` naming the baseline case; write a duration (\"4ms\") for an absolute limit".into(),
                    ),
                ))
            }
            (BoundValue::Duration(d), None) => Limit::Absolute(*d),
            (BoundValue::Duration(_), Some(_)) => {
                return Err(self.err(
                    Some(rb.at_most.span()),
                    ManifestErrorKind::Invalid(
                        "a duration `at_most` is absolute: drop `of`, or give a ratio".into(),
                    ),
                ))
            }
        };
        if rb.min_cores == Some(0) {
            return Err(invalid("min_cores must be at least 1".into()));
        }
        let bound = Bound {
            metric: rb.metric,
            case,
            limit,
            min_cores: rb.min_cores,
            device_class: rb.device_class.clone(),
            reason: rb.reason.clone(),
            line: self.site.line_of(&span),
        };
        let mut matched = cases.iter().filter(|c| bound.case.matches(c)).peekable();
        if matched.peek().is_none() {
            return Err(invalid("bound: `case` matches no case of the suite".into()));
        }
        for c in matched {
            if let Some(base) = bound.baseline_for(c) {
                if !names.contains(&base) {
                    return Err(invalid(format!(
                        "bound: the baseline `{base}` of `{}` is not a case of the suite",
                        c.name
                    )));
                }
            }
        }
        Ok(bound)
    }
}

fn selector(r: &RawSelector) -> CaseSelector {
    CaseSelector {
        fixture: r.fixture.clone(),
        view: r.view.clone(),
        resolution: r.resolution,
        threads: r.threads.map(|t| t.0),
        msaa: r.msaa.map(|m| m.0),
        pass: r.pass,
    }
}

/// The fixture's axis if it sets one, else the defaults', else the built-in.
fn pick<T, U>(
    fixture: &Option<raw::Axis<T>>,
    defaults: &Option<raw::Axis<T>>,
    builtin: Vec<U>,
    f: impl Fn(&T) -> U,
) -> Vec<U> {
    fixture
        .as_ref()
        .or(defaults.as_ref())
        .map_or(builtin, |a| a.0.iter().map(f).collect())
}

/// Why a fixture (`segments`: may hold '/') or view name is unusable, if it
/// is. Names are case-name segments: they must survive filters, paths on
/// every OS, CSV and being read as a regular expression.
fn name_problem(name: &str, segments: bool) -> Option<&'static str> {
    if name.is_empty() {
        return Some("names must not be empty");
    }
    let ok_char = |c: char| c.is_ascii_alphanumeric() || c == '-' || c == '_';
    if segments {
        if name.split('/').any(str::is_empty) {
            return Some("'/' separates non-empty segments (no leading, trailing or double '/')");
        }
        if !name.chars().all(|c| ok_char(c) || c == '/') {
            return Some("use only ASCII letters, digits, '-', '_' and '/'");
        }
    } else if !name.chars().all(ok_char) {
        return Some("use only ASCII letters, digits, '-' and '_'");
    }
    None
}

/// The repository root a suite belongs to: the parent of its `fixtures/`
/// folder, else the current directory.
pub fn root_of(suite: &Path) -> PathBuf {
    let abs = std::path::absolute(suite).unwrap_or_else(|_| suite.to_path_buf());
    abs.parent()
        .filter(|d| d.file_name().is_some_and(|n| n == "fixtures"))
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| std::env::current_dir().unwrap_or_default())
}
