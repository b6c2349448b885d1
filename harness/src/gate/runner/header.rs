//! The run header: device, driver, validation, host and environment, so that
//! results from different machines and runs can be told apart and compared.

use super::Runner;
use vkgate_renderer::Validation;
use vkgate_schema::{DeviceInfo, ExpectationsInfo, HostInfo, RunHeader, ValidationInfo};

/// The commit vkgate was built from (or "unknown").
pub const COMMIT: &str = env!("VKGATE_COMMIT");

/// Environment variables that change which driver runs or how.
const RELEVANT_ENV: &[&str] = &[
    "VK_ICD_FILENAMES",
    "VK_DRIVER_FILES",
    "VK_INSTANCE_LAYERS",
    "VK_LAYER_PATH",
    "VK_LOADER_LAYERS_ENABLE",
    "LP_NUM_THREADS",
    "MESA_VK_DEVICE_SELECT",
    "MESA_LOADER_DRIVER_OVERRIDE",
    "MVK_CONFIG_USE_METAL_ARGUMENT_BUFFERS",
    "DISPLAY",
];

pub fn run_header(r: &Runner) -> RunHeader {
    let mut h = RunHeader::new();
    h.vkgate_commit = Some(COMMIT.to_string());
    h.suite = r.opts.suite.display().to_string();
    h.filters = r.opts.filters.clone();
    h.exact = r.opts.exact;
    h.shard = r.opts.shard.map(|s| (s.index, s.count));
    h.flaky_is_failure = r.opts.flaky_is_failure;
    h.jobs = r.opts.jobs;
    h.target_profile = r
        .opts
        .profile
        .as_ref()
        .map(|p| format!("{} ({})", p.name, p.file.display()));
    h.target_paths = r
        .opts
        .profile
        .as_ref()
        .map(crate::gate::profile::intersect::paths)
        .unwrap_or_default();
    h.injected = r.opts.inject.iter().map(ToString::to_string).collect();
    h.device = device_info(&r.device);
    h.validation = ValidationInfo {
        enabled: r.opts.validation != Validation::Off && r.validation_layer.is_some(),
        sync: r.opts.validation == Validation::OnWithSync && r.validation_layer.is_some(),
        layer_version: r.validation_layer.clone(),
    };
    h.host = host_info();
    h.environment = RELEVANT_ENV
        .iter()
        .filter_map(|k| std::env::var(k).ok().map(|v| (k.to_string(), v)))
        .collect();
    h.expectations = ExpectationsInfo {
        device_folder: Some(r.device.driver.clone()),
        found: r.expectations.is_present(),
    };
    h
}

pub fn device_info(d: &vkgate_renderer::DeviceInfo) -> DeviceInfo {
    DeviceInfo {
        name: d.name.clone(),
        uuid: d.uuid.clone(),
        driver: d.driver.clone(),
        driver_id: d.driver_id_code,
        driver_version: d.driver_version.clone(),
        api_version: d.api_version.clone(),
        vendor_id: d.vendor_id,
        device_id: d.device_id,
        device_type: d.device_type.clone(),
    }
}

/// The vector instruction sets that llvmpipe and SwiftShader generate code
/// for, as `/proc/cpuinfo` names them (x86 `flags`, Arm `Features`).
const VECTOR_FEATURES: &[&str] = &[
    "sse4_1", "sse4_2", "avx", "avx2", "fma", "f16c", "avx512f", "avx512bw", "avx512dq",
    "avx512vl", "asimd", "sve", "sve2",
];

/// The CPU's model name and its vector features (see [`VECTOR_FEATURES`]),
/// from the text of `/proc/cpuinfo`.
fn cpu_from_cpuinfo(cpuinfo: &str) -> (Option<String>, String) {
    let field = |name: &str| {
        cpuinfo.lines().find_map(|l| {
            let (key, value) = l.split_once(':')?;
            (key.trim() == name).then(|| value.trim())
        })
    };
    let model = field("model name").map(str::to_string);
    let offered: Vec<&str> = field("flags")
        .or_else(|| field("Features"))
        .unwrap_or_default()
        .split_whitespace()
        .collect();
    let features = VECTOR_FEATURES
        .iter()
        .filter(|f| offered.contains(f))
        .copied()
        .collect::<Vec<_>>()
        .join(" ");
    (model, features)
}

pub fn host_info() -> HostInfo {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let (model, cpu_features) = cpu_from_cpuinfo(&cpuinfo);
    let cpu = model.unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get() as u32);
    let os = std::fs::read_to_string("/etc/os-release")
        .ok()
        .and_then(|s| {
            s.lines().find_map(|l| {
                l.strip_prefix("PRETTY_NAME=")
                    .map(|v| v.trim_matches('"').to_string())
            })
        })
        .unwrap_or_else(|| std::env::consts::OS.to_string());
    let hostname = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    HostInfo {
        cpu,
        cpu_features,
        cores,
        os,
        hostname,
    }
}

/// What the run reads, recorded before its first case: the planned case
/// count, the references folder (absolute), the BLAKE3 of the manifest and
/// of every file in the reference folders its cases use (the device
/// family's overrides included), and the meshes it reads from outside the
/// suite's repository.
pub fn record_inputs(r: &Runner, cases: &[&crate::gate::suite::Case], h: &mut RunHeader) {
    use std::path::{Path, PathBuf};
    h.planned_cases = Some(cases.len());
    h.references = Some(
        std::path::absolute(&r.opts.references)
            .unwrap_or_else(|_| r.opts.references.clone())
            .display()
            .to_string(),
    );
    h.suite_digest = file_digest(&r.opts.suite);
    let overrides = crate::gate::references::override_dir(&r.device.driver);
    let folders: std::collections::BTreeSet<PathBuf> = cases
        .iter()
        .filter_map(|c| {
            crate::gate::references::reference_path(&r.suite, c)
                .parent()
                .map(Path::to_owned)
        })
        .flat_map(|f| [overrides.join(&f), f])
        .collect();
    let folders: Vec<PathBuf> = folders.into_iter().collect();
    let (all, each) = reference_digests(&r.opts.references, &folders);
    h.references_digest = Some(all);
    h.reference_files = each;
    let repo = crate::gate::suite::root_of(&r.opts.suite);
    h.meshes_outside_suite = r
        .suite
        .fixtures
        .iter()
        .filter_map(|f| f.source.mesh())
        .filter(|m| !m.starts_with(&repo))
        .map(|m| m.display().to_string())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
}

/// `blake3:<hex>` of a file's bytes; `None` when it cannot be read (the run
/// has already read the manifest, so this only happens when it changed
/// under us, and the header then says nothing rather than something wrong).
pub fn file_digest(path: &std::path::Path) -> Option<String> {
    let mut h = blake3::Hasher::new();
    h.update_reader(std::fs::File::open(path).ok()?).ok()?;
    Some(format!("blake3:{}", h.finalize().to_hex()))
}

/// `blake3:<hex>` over every regular file in the given folders under `root`
/// (each a case's reference folder, relative to `root`), in sorted order,
/// each hashed with its relative path and length so that moving or
/// splitting bytes between files changes the digest. Folders that do not
/// exist add nothing: a case without its reference fails on its own.
pub fn references_digest(root: &std::path::Path, folders: &[std::path::PathBuf]) -> String {
    reference_digests(root, folders).0
}

/// [`references_digest`], and each of its files with the `blake3:<hex>` of
/// its bytes, by its path relative to `root`: every file read once.
pub fn reference_digests(
    root: &std::path::Path,
    folders: &[std::path::PathBuf],
) -> (String, std::collections::BTreeMap<String, String>) {
    let mut h = blake3::Hasher::new();
    let mut each = std::collections::BTreeMap::new();
    for rel in &files_in(root, folders) {
        let Ok(bytes) = std::fs::read(root.join(rel)) else {
            continue;
        };
        let name = rel.to_string_lossy();
        h.update(&(name.len() as u64).to_le_bytes());
        h.update(name.as_bytes());
        h.update(&(bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
        each.insert(
            name.into_owned(),
            format!("blake3:{}", blake3::hash(&bytes).to_hex()),
        );
    }
    (format!("blake3:{}", h.finalize().to_hex()), each)
}

/// Every regular file in `folders` (relative to `root`), relative, sorted.
fn files_in(root: &std::path::Path, folders: &[std::path::PathBuf]) -> Vec<std::path::PathBuf> {
    let mut files: Vec<std::path::PathBuf> = vec![];
    for rel in folders {
        let Ok(entries) = std::fs::read_dir(root.join(rel)) else {
            continue;
        };
        for e in entries.flatten() {
            if e.file_type().is_ok_and(|t| t.is_file()) {
                files.push(rel.join(e.file_name()));
            }
        }
    }
    files.sort();
    files.dedup();
    files
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_digest_changes_with_any_byte_or_name_and_ignores_other_folders() {
        let dir = std::env::temp_dir().join(format!("vkgate-refdigest-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("a/b")).unwrap();
        std::fs::create_dir_all(dir.join("other")).unwrap();
        std::fs::write(dir.join("a/b/msaa-1.png"), b"one").unwrap();
        std::fs::write(dir.join("a/b/msaa-1.png.json"), b"{}").unwrap();
        let folders = [std::path::PathBuf::from("a/b")];
        let first = references_digest(&dir, &folders);
        assert!(first.starts_with("blake3:"));
        std::fs::write(dir.join("other/x.png"), b"unrelated").unwrap();
        assert_eq!(references_digest(&dir, &folders), first);
        std::fs::write(dir.join("a/b/msaa-1.png"), b"onE").unwrap();
        let changed = references_digest(&dir, &folders);
        assert_ne!(changed, first);
        std::fs::rename(dir.join("a/b/msaa-1.png"), dir.join("a/b/msaa-2.png")).unwrap();
        assert_ne!(references_digest(&dir, &folders), changed);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn file_digest_is_blake3_of_the_bytes() {
        let p = std::env::temp_dir().join(format!("vkgate-filedigest-{}", std::process::id()));
        std::fs::write(&p, b"abc").unwrap();
        assert_eq!(
            file_digest(&p).unwrap(),
            format!("blake3:{}", blake3::hash(b"abc").to_hex())
        );
        let _ = std::fs::remove_file(&p);
    }

    #[test]
    fn cpu_model_and_vector_features_from_cpuinfo() {
        let x86 = "processor\t: 0\nmodel name\t: AMD EPYC\nflags\t\t: fpu sse2 sse4_1 sse4_2 fma avx avx2 avx512f avx512bw rdrand\n\nprocessor\t: 1\n";
        assert_eq!(
            cpu_from_cpuinfo(x86),
            (
                Some("AMD EPYC".to_string()),
                "sse4_1 sse4_2 avx avx2 fma avx512f avx512bw".to_string()
            )
        );
        let arm = "processor\t: 0\nBogoMIPS\t: 50.00\nFeatures\t: fp asimd evtstrm aes sve\n";
        assert_eq!(cpu_from_cpuinfo(arm), (None, "asimd sve".to_string()));
        assert_eq!(cpu_from_cpuinfo(""), (None, String::new()));
    }
}
