//! `vkgate load-bench MESH`: loading a large mesh, side by side with tobj
//! parsing the same file alone, in one run.
//!
//! Each phase runs in a child process of its own (`--phase`), so that each
//! has its own peak resident memory (`getrusage`), and the phases are
//! interleaved round by round so that drift on a shared machine falls on
//! all of them. The file is read once first, so no phase pays for the disk.
//!
//! Phases: `tobj` (tobj's parse alone with the loader's options,
//! materials included, no textures
//! decoded), `load` (vkgate's whole load: parse, texture decode and mips,
//! the cache off), `cached` (the same through a warm mesh cache), and
//! `first-frame` (load, upload, and the first frame at 1920x1080 MSAA 4).

use std::io::Read as _;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use crate::measure::error::MeasureError;

type BenchResult = Result<i32, MeasureError>;

/// A file the benchmark could not read, or a child it could not run.
fn io(path: &Path) -> impl FnOnce(std::io::Error) -> MeasureError + '_ {
    move |source| MeasureError::Io {
        path: path.to_owned(),
        source,
    }
}

pub const PHASES: [&str; 4] = ["tobj", "load", "cached", "first-frame"];

/// What one child reports: its timings (ms, by part) and peak RSS.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct PhaseReport {
    pub phase: String,
    pub parts: Vec<(String, f64)>,
    pub peak_rss_bytes: u64,
}

impl PhaseReport {
    fn total_ms(&self) -> f64 {
        self.parts.iter().map(|(_, ms)| ms).sum()
    }
}

fn peak_rss_bytes() -> u64 {
    // SAFETY: getrusage writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: a valid pointer to a rusage struct.
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return 0;
    }
    u.ru_maxrss.max(0) as u64 * 1024 // kilobytes on Linux
}

/// Runs one phase in this process and prints its report as one JSON line.
/// The cache is the process's (`--cache DIR` or `--no-cache`, which the
/// benchmark passes each child).
pub fn run_phase(
    mesh: &Path,
    phase: &str,
    device: Option<&str>,
    inputs: &crate::gate::inputs::Inputs,
) -> BenchResult {
    let mut parts = vec![];
    let ms = |t: Instant| t.elapsed().as_secs_f64() * 1e3;
    match phase {
        "tobj" => {
            let t = Instant::now();
            let (models, materials) =
                tobj::load_obj(mesh, &vkgate_renderer::scene::TOBJ_OPTIONS)
                    .map_err(|e| MeasureError::Input(format!("{}: tobj: {e}", mesh.display())))?;
            let triangles: usize = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
            parts.push(("parse".into(), ms(t)));
            std::hint::black_box((triangles, materials.map(|m| m.len()).ok()));
        }
        "load" | "cached" => {
            let t = Instant::now();
            let (scene, outcome) = inputs
                .load_scene(mesh)
                .map_err(crate::gate::error::GateError::from)?;
            parts.push(("load".into(), ms(t)));
            if phase == "cached" && outcome != crate::gate::mesh_cache::Outcome::Hit {
                crate::errln!("vkgate: load-bench: the cache was not warm ({outcome:?})");
            }
            std::hint::black_box(scene.triangle_count());
        }
        "first-frame" => {
            let t = Instant::now();
            let scene = vkgate_renderer::scene::Scene::load_with(mesh, &inputs.scene)
                .map_err(crate::gate::error::GateError::from)?;
            parts.push(("load".into(), ms(t)));
            let choice = device.map_or(
                vkgate_renderer::DeviceChoice::Default,
                vkgate_renderer::DeviceChoice::parse,
            );
            let mut r = vkgate_renderer::Renderer::new(&choice, vkgate_renderer::Validation::Off)?;
            let t = Instant::now();
            let id = r.load(&scene)?;
            drop(scene);
            parts.push(("upload".into(), ms(t)));
            let mut cfg = vkgate_renderer::RenderConfig::new(1920, 1080);
            cfg.samples = if r.info().supports_samples(4) {
                vkgate_renderer::SampleCount::X4
            } else {
                vkgate_renderer::SampleCount::X1
            };
            cfg.threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(16));
            cfg.pass = vkgate_renderer::PassKind::Tiled;
            let t = Instant::now();
            r.render(id, &cfg)?;
            parts.push(("first frame".into(), ms(t)));
        }
        other => {
            return Err(MeasureError::Input(format!(
                "--phase {other}: expected one of {}",
                PHASES.join(", ")
            )))
        }
    }
    let report = PhaseReport {
        phase: phase.into(),
        parts,
        peak_rss_bytes: peak_rss_bytes(),
    };
    crate::outln!("{}", serde_json::to_string(&report).unwrap_or_default());
    Ok(vkgate_schema::exit::SUCCESS)
}

/// The whole benchmark: every phase `rounds` times, interleaved.
pub fn run(mesh: &Path, rounds: u32, device: Option<&str>) -> BenchResult {
    let len = std::fs::metadata(mesh).map_err(io(mesh))?.len();
    // Into the page cache, so that the first phase does not pay the disk.
    let mut f = std::fs::File::open(mesh).map_err(io(mesh))?;
    let mut buf = vec![0u8; 8 << 20];
    while f.read(&mut buf).map_err(io(mesh))? > 0 {}
    drop(buf);
    let cache = std::env::temp_dir().join(format!("vkgate-load-bench-{}", std::process::id()));
    let exe = std::env::current_exe().map_err(io(Path::new("/proc/self/exe")))?;
    let child = |phase: &str| -> Result<PhaseReport, MeasureError> {
        let mut c = Command::new(&exe);
        c.arg("load-bench").arg(mesh).args(["--phase", phase]);
        if phase == "cached" {
            c.arg("--cache").arg(&cache);
        } else {
            c.arg("--no-cache");
        }
        if let Some(d) = device {
            c.args(["--device", d]);
        }
        let out = c.output().map_err(io(&exe))?;
        let text = String::from_utf8_lossy(&out.stdout);
        let line = text.lines().rev().find(|l| l.starts_with('{'));
        match (out.status.success(), line) {
            (true, Some(l)) => serde_json::from_str(l)
                .map_err(|e| MeasureError::Input(format!("phase {phase}: {e}: {l}"))),
            _ => Err(MeasureError::Input(format!(
                "phase {phase} failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            ))),
        }
    };
    // Warm the cache (a `cached` phase that stores the entry).
    child("cached")?;
    let mut reports: Vec<PhaseReport> = vec![];
    for round in 1..=rounds.max(1) {
        for phase in PHASES {
            let r = child(phase)?;
            crate::errln!(
                "vkgate: round {round} {phase}: {:.0} ms, peak RSS {:.0} MB",
                r.total_ms(),
                r.peak_rss_bytes as f64 / 1e6
            );
            reports.push(r);
        }
    }
    let _ = std::fs::remove_dir_all(&cache);
    crate::outln!("{}", table(mesh, len, &reports));
    Ok(vkgate_schema::exit::SUCCESS)
}

fn median(v: &mut [f64]) -> f64 {
    crate::stats::median(v).unwrap_or(f64::NAN)
}

/// The side-by-side table: per phase its parts' medians over the rounds,
/// its peak RSS (the largest over the rounds) against the file's size, and
/// vkgate's load (and load + upload) against tobj's parse.
pub fn table(mesh: &Path, file_bytes: u64, reports: &[PhaseReport]) -> String {
    let mut s = format!(
        "## Loading {} ({:.0} MB)\n\n| phase | parts (median ms) | total ms (median) | peak RSS MB | RSS / file |\n|---|---|---:|---:|---:|\n",
        mesh.display(),
        file_bytes as f64 / 1e6
    );
    let mut totals: std::collections::BTreeMap<&str, f64> = Default::default();
    let mut part_medians: std::collections::BTreeMap<(&str, String), f64> = Default::default();
    for phase in PHASES {
        let of: Vec<&PhaseReport> = reports.iter().filter(|r| r.phase == phase).collect();
        if of.is_empty() {
            continue;
        }
        let mut names: Vec<String> = vec![];
        for r in &of {
            for (n, _) in &r.parts {
                if !names.contains(n) {
                    names.push(n.clone());
                }
            }
        }
        let parts: Vec<String> = names
            .iter()
            .map(|n| {
                let mut v: Vec<f64> = of
                    .iter()
                    .flat_map(|r| r.parts.iter().filter(|(m, _)| m == n).map(|(_, ms)| *ms))
                    .collect();
                let m = median(&mut v);
                part_medians.insert((phase, n.clone()), m);
                format!("{n} {m:.0}")
            })
            .collect();
        let mut t: Vec<f64> = of.iter().map(|r| r.total_ms()).collect();
        let total = median(&mut t);
        totals.insert(phase, total);
        let rss = of.iter().map(|r| r.peak_rss_bytes).max().unwrap_or(0);
        s += &format!(
            "| {phase} | {} | {total:.0} | {:.0} | {:.2}× |\n",
            parts.join(", "),
            rss as f64 / 1e6,
            rss as f64 / file_bytes.max(1) as f64
        );
    }
    if let (Some(tobj), Some(load)) = (totals.get("tobj"), totals.get("load")) {
        s += &format!(
            "\nvkgate's load against tobj's parse alone: {:.2}×",
            load / tobj
        );
        let upload = part_medians.get(&("first-frame", "upload".to_string()));
        if let Some(up) = upload {
            s += &format!("; load + upload: {:.2}×", (load + up) / tobj);
        }
        s += ".\n";
    }
    if let Some(c) = totals.get("cached") {
        s += &format!("Cached load: {c:.0} ms.\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_sets_load_beside_tobj() {
        let r = |phase: &str, parts: &[(&str, f64)], rss: u64| PhaseReport {
            phase: phase.into(),
            parts: parts.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
            peak_rss_bytes: rss,
        };
        let reports = [
            r("tobj", &[("parse", 1000.0)], 2_000_000_000),
            r("load", &[("load", 1500.0)], 2_100_000_000),
            r("cached", &[("load", 90.0)], 300_000_000),
            r(
                "first-frame",
                &[("load", 1500.0), ("upload", 200.0), ("first frame", 50.0)],
                2_200_000_000,
            ),
            r("tobj", &[("parse", 1100.0)], 2_000_000_000),
            r("load", &[("load", 1300.0)], 2_000_000_000),
        ];
        insta::assert_snapshot!(table(Path::new("seed.obj"), 1_000_000_000, &reports));
    }
}
