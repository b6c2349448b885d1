//! The results schema: what `results.jsonl` and `results.json` hold, and what
//! every writer and reader (report, merge, bless, tests) shares.
//!
//! Stability rules (as `nextest-metadata` keeps them):
//!
//! - fields are only ever added, never renamed or repurposed; a change that
//!   breaks readers bumps [`SCHEMA_VERSION`];
//! - readers ignore fields they do not know, and every field added after
//!   version 1 has a serde default, so older files still read;
//! - the on-disk format is the contract. The Rust types are not
//!   `#[non_exhaustive]`, because vkgate, in another crate, writes them
//!   with struct literals; a reader outside vkgate should match them with
//!   `..` and build them with the constructors or `..Default::default()`,
//!   so that an added field does not break it.
//!
//! Times are milliseconds as `f64` unless the name says otherwise; paths are
//! relative to the run folder, with `/` separators.

use crate::outcome::{Outcome, Verdict};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::{SystemTime, UNIX_EPOCH};

/// Version of the on-disk schema, written in every run header.
///
/// - 1: the first schema.
/// - 2: every case carries its structured [`CaseKey`] (additive: version-1
///   files still read, their keys recovered from the names on load).
pub const SCHEMA_VERSION: u32 = 2;

/// Everything known about a run before its first case: what ran, where, how.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunHeader {
    pub schema_version: u32,
    /// `CARGO_PKG_VERSION` of the vkgate that ran.
    pub vkgate_version: String,
    /// Git commit vkgate was built from, when known (the caller fills it).
    pub vkgate_commit: Option<String>,
    /// RFC 3339 UTC, e.g. `2024-05-01T12:34:56.789Z` (see [`format_rfc3339`]).
    pub started_at: String,
    /// The suite manifest, as given on the command line.
    pub suite: String,
    /// The filters given on the command line, in order.
    pub filters: Vec<String>,
    /// Whether filters matched whole names (`--exact`).
    pub exact: bool,
    /// `--shard I/N` as `(I, N)`, I counted from 1.
    pub shard: Option<(u32, u32)>,
    /// Whether flakes fail the run (`--flaky-result=fail`); the writers
    /// follow it so that a rebuilt report agrees with the run's exit status.
    pub flaky_is_failure: bool,
    pub device: DeviceInfo,
    pub validation: ValidationInfo,
    pub host: HostInfo,
    /// Environment variables that change what the driver does
    /// (`VK_ICD_FILENAMES`, `VK_DRIVER_FILES`, `VK_INSTANCE_LAYERS`,
    /// `LP_NUM_THREADS`, `MESA_*`, …), as the caller collected them.
    pub environment: BTreeMap<String, String>,
    pub expectations: ExpectationsInfo,
    /// How many cases the run set out to run (skips included): a partial
    /// run says how far it got.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub planned_cases: Option<usize>,
    /// The references folder the run compared with (absolute): where
    /// `bless` writes by default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub references: Option<String>,
    /// BLAKE3 of the suite manifest's bytes, `blake3:<hex>`: two runs with
    /// the same digest ran the same manifest, wherever it lay.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub suite_digest: Option<String>,
    /// BLAKE3 over every file in the reference folders the run's cases
    /// read (pictures, envelopes, provenance), each with its path relative
    /// to the references folder: a changed reference changes it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub references_digest: Option<String>,
    /// The same files one by one: path relative to the references folder
    /// → `blake3:<hex>` of its bytes, so that `report NEW BASE` can say
    /// which reference or envelope changed between two runs.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub reference_files: BTreeMap<String, String>,
    /// Mesh files the manifest names outside the suite's repository (by
    /// absolute path or `..`), absolute: what the run read from elsewhere.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub meshes_outside_suite: Vec<String>,
    /// The target profile the run behaved as (`--profile`): its name and
    /// file, `VP_ANDROID_baseline_2022 (ci/profiles/…json)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_profile: Option<String>,
    /// The portability paths the target made the run take (fences instead
    /// of a timeline semaphore, D16 depth, CPU timings only, no LOD bias).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub target_paths: Vec<String>,
    /// Cases run at once (`--jobs`); above 1 they share the CPU and the
    /// device, and the report says so beside its timings.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub jobs: usize,
    /// Faults injected into every case (`--inject`), e.g. `slow-gpu=25%`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub injected: Vec<String>,
}

impl RunHeader {
    /// A header for this build of vkgate, started now; the caller fills the rest.
    pub fn new() -> Self {
        RunHeader {
            schema_version: SCHEMA_VERSION,
            vkgate_version: env!("CARGO_PKG_VERSION").to_owned(),
            started_at: format_rfc3339(SystemTime::now()),
            ..RunHeader::default()
        }
    }
}

/// The Vulkan device a run used.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct DeviceInfo {
    /// `VkPhysicalDeviceProperties::deviceName`.
    pub name: String,
    /// `VkPhysicalDeviceIDProperties::deviceUUID`, lowercase hex.
    pub uuid: String,
    /// Canonical driver name from the driver ID: `lavapipe`, `nvidia`, `radv`, …
    pub driver: String,
    /// Raw `VkDriverId`.
    pub driver_id: u32,
    /// Driver version decoded per vendor, e.g. `24.0.5` or `550.54.14`.
    pub driver_version: String,
    /// Vulkan API version, e.g. `1.3.278`.
    pub api_version: String,
    pub vendor_id: u32,
    pub device_id: u32,
    /// `discrete-gpu`, `integrated-gpu`, `virtual-gpu`, `cpu` or `other`.
    pub device_type: String,
}

impl DeviceInfo {
    /// `name, driver version`, as failure lists show it.
    pub fn describe(&self) -> String {
        format!("{}, {} {}", self.name, self.driver, self.driver_version)
    }
}

/// Whether the validation layers watched the run.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct ValidationInfo {
    pub enabled: bool,
    /// Synchronisation validation on.
    pub sync: bool,
    /// Version of the validation layer found, when enabled.
    pub layer_version: Option<String>,
}

impl ValidationInfo {
    pub fn describe(&self) -> String {
        if !self.enabled {
            return "validation off".to_owned();
        }
        let mut s = "validation on".to_owned();
        if self.sync {
            s.push_str(" + sync");
        }
        if let Some(v) = &self.layer_version {
            s.push_str(&format!(" (layer {v})"));
        }
        s
    }
}

/// The machine the run was on.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct HostInfo {
    pub cpu: String,
    /// The vector instruction sets the CPU offers, of those a CPU Vulkan
    /// implementation's code generation uses (`avx2 avx512f fma …`): its
    /// rounding can follow them, so a reference says which it was made with.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub cpu_features: String,
    pub cores: u32,
    pub os: String,
    /// The machine's name (junit's `hostname`); empty when unknown.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub hostname: String,
}

/// Which expectations judged the run.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExpectationsInfo {
    /// `ci/expectations/<device>` as looked up (found or not).
    pub device_folder: Option<String>,
    /// Whether that folder existed; when not, every failure is a regression.
    pub found: bool,
}

/// One finished case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// `fixture/view/WxH/threads-N/msaa-M/pass-P`.
    pub name: String,
    /// The axes of the case, so that readers never take the name apart.
    /// `None` only for results that are not suite cases (accuracy points).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub key: Option<CaseKey>,
    /// The first run's outcome: what the expectations judged.
    pub outcome: Outcome,
    pub verdict: Verdict,
    /// The outcome `fails.csv` lists for the case; `None` when it is not
    /// listed (then `pass` was expected).
    #[serde(default)]
    pub expected: Option<Outcome>,
    /// Why it failed or skipped (by how much, which capability); may be empty.
    #[serde(default)]
    pub message: String,
    /// The outcome of every run: the first, then each rerun.
    #[serde(default)]
    pub attempts: Vec<Outcome>,
    /// Wall time of the case, reruns included.
    #[serde(default)]
    pub duration_ms: f64,
    /// Comparison metrics (`differing_pixels`, `flip_mean`, `psnr`, …).
    /// Non-finite values are stored as the strings `inf`, `-inf`, `nan`.
    #[serde(default, with = "float_map")]
    pub metrics: BTreeMap<String, f64>,
    #[serde(default)]
    pub timings: Option<CaseTimings>,
    /// Bytes the attachments move per frame, from the load/store model.
    #[serde(default)]
    pub attachment_bytes: Option<AttachmentBytes>,
    /// What the renderer chose instead of what was asked, for a person to read
    /// (e.g. `lazily allocated memory not available: device-local used`).
    #[serde(default)]
    pub notes: Vec<String>,
    #[serde(default)]
    pub images: CaseImages,
    /// This case's picture against the same case under another pass
    /// configuration that must draw the same image.
    #[serde(default)]
    pub equivalence: Option<Equivalence>,
    /// A digest of the picture (`compare::picture_digest`: BLAKE3 of the
    /// pixels and the size; FNV-1a in run folders written before it), so
    /// that the equivalence check and bless can tell whether cases drew the
    /// same picture without reading it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub picture_digest: Option<String>,
    /// The reference file the case was compared with, as the run named it
    /// (the references folder as given, then the picture's path): failures
    /// that share it share a cause.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_file: Option<String>,
}

impl CaseResult {
    /// A case with the given status and nothing else recorded.
    pub fn new(name: impl Into<String>, outcome: Outcome, verdict: Verdict) -> Self {
        CaseResult {
            name: name.into(),
            key: None,
            outcome,
            verdict,
            expected: None,
            message: String::new(),
            attempts: vec![outcome],
            duration_ms: 0.0,
            metrics: BTreeMap::new(),
            timings: None,
            attachment_bytes: None,
            notes: Vec::new(),
            images: CaseImages::default(),
            equivalence: None,
            picture_digest: None,
            reference_file: None,
        }
    }

    /// The fixture (the whole name for a result that is not a suite case).
    pub fn fixture(&self) -> &str {
        self.key.as_ref().map_or(&self.name, |k| &k.fixture)
    }

    /// The render-pass configuration.
    pub fn pass_config(&self) -> Option<&str> {
        self.key.as_ref().map(|k| k.pass.as_str())
    }

    /// What was expected, as a word: the listed outcome, `flaky` for a known
    /// flake, `pass` otherwise.
    pub fn expected_name(&self) -> &'static str {
        match (self.verdict, self.expected) {
            (Verdict::KnownFlake, _) => "flaky",
            (_, Some(o)) => o.name(),
            (_, None) => "pass",
        }
    }
}

/// The axes of a case: one point of fixture × view × size × threads × MSAA
/// × pass configuration.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct CaseKey {
    /// May hold slashes (`fault/wrong-image`).
    pub fixture: String,
    pub view: String,
    /// Width and height in pixels.
    pub size: [u32; 2],
    pub threads: u32,
    pub msaa: u32,
    /// The configuration's name (`tiled`, `two-pass`, …).
    pub pass: String,
}

impl CaseKey {
    pub fn new(
        fixture: impl Into<String>,
        view: impl Into<String>,
        size: [u32; 2],
        threads: u32,
        msaa: u32,
        pass: impl Into<String>,
    ) -> CaseKey {
        CaseKey {
            fixture: fixture.into(),
            view: view.into(),
            size,
            threads,
            msaa,
            pass: pass.into(),
        }
    }

    /// Recovers the key of a case name written by a schema-1 run: the only
    /// place a name is taken apart. `None` when `name` is not a case name.
    pub fn from_legacy_name(name: &str) -> Option<CaseKey> {
        let mut parts = name.rsplitn(6, '/');
        let pass = parts.next()?.strip_prefix("pass-")?;
        let msaa = parts.next()?.strip_prefix("msaa-")?.parse().ok()?;
        let threads = parts.next()?.strip_prefix("threads-")?.parse().ok()?;
        let (w, h) = parts.next()?.split_once('x')?;
        let size = [w.parse().ok()?, h.parse().ok()?];
        let view = parts.next()?;
        let fixture = parts.next()?;
        (!fixture.is_empty() && !view.is_empty())
            .then(|| CaseKey::new(fixture, view, size, threads, msaa, pass))
    }

    /// The key without its thread count and pass: the cases that must draw
    /// one picture (within the plain or the post-processed family).
    pub fn picture_group(&self) -> String {
        format!(
            "{}/{}/{}x{}/msaa-{}",
            self.fixture, self.view, self.size[0], self.size[1], self.msaa
        )
    }
}

/// Attachment traffic of one frame, from the load/store model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct AttachmentBytes {
    pub loaded: u64,
    pub stored: u64,
}

impl AttachmentBytes {
    pub fn new(loaded: u64, stored: u64) -> Self {
        AttachmentBytes { loaded, stored }
    }
}

/// Where a case's pictures were written, relative to the run folder.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct CaseImages {
    /// The case's picture, kept for every case that drew one, so that the
    /// parent (and `merge`) can compare equivalence groups across workers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub picture: Option<String>,
    pub actual: Option<String>,
    pub reference: Option<String>,
    pub diff: Option<String>,
}

/// The comparison of a case's picture with the same case under another pass
/// configuration.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Equivalence {
    /// The other case's name.
    pub against: String,
    pub differing_pixels: u64,
    pub passed: bool,
}

impl Equivalence {
    pub fn new(against: impl Into<String>, differing_pixels: u64, passed: bool) -> Self {
        Equivalence {
            against: against.into(),
            differing_pixels,
            passed,
        }
    }
}

/// Where a case's time went. Milliseconds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CaseTimings {
    /// The scene's upload, on the case that loaded it; `None` when the
    /// scene came from the worker's cache (its upload was another case's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upload_ms: Option<f64>,
    /// Wall time of all recording, secondaries and primary.
    pub record_ms: f64,
    pub primary_record_ms: f64,
    /// One span per recording thread.
    pub threads: Vec<ThreadSpan>,
    pub submit_ms: f64,
    pub wait_ms: f64,
    /// After the wait, outside `record_ms` (median frame): resetting the
    /// recording threads' command pools for the frame's slot, so that the
    /// next frame records into empty pools. Before this field existed the
    /// reset was inside `record_ms`, so a base run without it records
    /// slower by the reset's time.
    pub pool_reset_ms: f64,
    pub readback_ms: f64,
    pub compare_ms: f64,
    /// GPU time of the whole frame, from timestamps; `None` where the queue
    /// has no timestamps.
    pub gpu_ms: Option<f64>,
    /// GPU time per segment: `clear`, `pass`, `resolve`, `post`.
    pub gpu_segments: BTreeMap<String, f64>,
    /// Process CPU time over wall time while rendering (1.0 = one core busy).
    pub cpu_utilisation: Option<f64>,
    /// Raw per-frame samples of `--repeat K`, kept so reports can compare runs.
    pub samples: Option<Samples>,
    /// Summary statistics of the samples (median, p95, min, cv, …), computed
    /// by the caller; non-finite values are stored as strings.
    #[serde(with = "float_map")]
    pub stats: BTreeMap<String, f64>,
}

/// What one recording thread did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ThreadSpan {
    /// OS thread id.
    pub thread: String,
    /// Command pool handle.
    pub pool: String,
    pub first_chunk: u32,
    pub chunks: u32,
    /// From the start of recording.
    pub start_ms: f64,
    pub end_ms: f64,
}

impl ThreadSpan {
    pub fn new(
        thread: impl Into<String>,
        pool: impl Into<String>,
        first_chunk: u32,
        chunks: u32,
        start_ms: f64,
        end_ms: f64,
    ) -> Self {
        ThreadSpan {
            thread: thread.into(),
            pool: pool.into(),
            first_chunk,
            chunks,
            start_ms,
            end_ms,
        }
    }
}

/// Raw samples of repeated frames, one entry per frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Samples {
    pub gpu_ms: Vec<f64>,
    pub frame_ms: Vec<f64>,
    pub record_ms: Vec<f64>,
    /// How many threads recorded each frame: the pool's frames may be
    /// recorded by fewer than the case's thread count, a late thread not
    /// being waited for. Empty in runs from before it was kept.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub recording_threads: Vec<f64>,
}

/// A whole run: `results.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results {
    pub header: RunHeader,
    pub cases: Vec<CaseResult>,
    /// Wall time of the run; 0 when unknown (rebuilt from the journal).
    #[serde(default)]
    pub wall_ms: f64,
    /// Time the harness itself spent (everything but rendering and
    /// comparing), when measured: of the workers' time, `jobs` × wall time,
    /// so that parallel cases do not hide it.
    #[serde(default)]
    pub harness_ms: Option<f64>,
    /// Rebuilt from `results.jsonl` because the run did not write
    /// `results.json`: the run was interrupted and may lack cases.
    #[serde(default)]
    pub partial: bool,
    /// The cases in flight when a signal stopped the run: killed, neither
    /// recorded as results nor rerun.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub interrupted: Vec<String>,
}

/// How many cases ended in each outcome and each verdict. Every outcome and
/// verdict has an entry, zero or not.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Counts {
    pub total: usize,
    pub outcomes: BTreeMap<Outcome, usize>,
    pub verdicts: BTreeMap<Verdict, usize>,
}

impl Counts {
    pub fn outcome(&self, o: Outcome) -> usize {
        self.outcomes.get(&o).copied().unwrap_or(0)
    }

    pub fn verdict(&self, v: Verdict) -> usize {
        self.verdicts.get(&v).copied().unwrap_or(0)
    }
}

/// Every verdict, in the order reports list them.
pub const VERDICTS: [Verdict; 7] = [
    Verdict::Regression,
    Verdict::UnexpectedPass,
    Verdict::Flake,
    Verdict::KnownFlake,
    Verdict::ExpectedFail,
    Verdict::Skip,
    Verdict::Pass,
];

impl Results {
    /// The workers' time: `jobs` × wall time (with several jobs the cases'
    /// work adds up to more than the wall time).
    pub fn workers_ms(&self) -> f64 {
        self.wall_ms * self.header.jobs.max(1) as f64
    }

    /// The harness's share of the workers' time, in percent.
    pub fn harness_percent(&self) -> Option<f64> {
        let capacity = self.workers_ms();
        self.harness_ms
            .filter(|_| capacity > 0.0)
            .map(|h| 100.0 * h / capacity)
    }

    pub fn new(header: RunHeader, cases: Vec<CaseResult>, wall_ms: f64) -> Self {
        Results {
            header,
            cases,
            wall_ms,
            harness_ms: None,
            partial: false,
            interrupted: vec![],
        }
    }

    pub fn counts(&self) -> Counts {
        let mut outcomes: BTreeMap<Outcome, usize> = Outcome::ALL.iter().map(|&o| (o, 0)).collect();
        let mut verdicts: BTreeMap<Verdict, usize> = VERDICTS.iter().map(|&v| (v, 0)).collect();
        for case in &self.cases {
            *outcomes.entry(case.outcome).or_default() += 1;
            *verdicts.entry(case.verdict).or_default() += 1;
        }
        Counts {
            total: self.cases.len(),
            outcomes,
            verdicts,
        }
    }

    /// The cases that make the run fail, in the order they are stored.
    pub fn regressions(&self, flaky_is_failure: bool) -> Vec<&CaseResult> {
        self.cases
            .iter()
            .filter(|c| c.verdict.is_regression(flaky_is_failure))
            .collect()
    }

    /// The case with this name.
    pub fn case(&self, name: &str) -> Option<&CaseResult> {
        self.cases.iter().find(|c| c.name == name)
    }
}

/// Formats a time as RFC 3339 in UTC with milliseconds:
/// `2024-05-01T12:34:56.789Z`. Times before 1970 clamp to the epoch.
pub fn format_rfc3339(t: SystemTime) -> String {
    // humantime (already a dependency, for durations) panics before the
    // epoch: clamp first.
    humantime::format_rfc3339_millis(t.max(UNIX_EPOCH)).to_string()
}

/// Serde for `BTreeMap<String, f64>` that keeps non-finite values (a PSNR of
/// identical images is infinite; JSON has no infinity, and serde_json would
/// write `null` and then refuse to read it back).
mod float_map {
    use serde::de::{self, Deserializer, Visitor};
    use serde::ser::{SerializeMap, Serializer};
    use serde::Deserialize;
    use std::collections::BTreeMap;
    use std::fmt;

    pub fn serialize<S: Serializer>(map: &BTreeMap<String, f64>, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(map.len()))?;
        for (k, v) in map {
            if v.is_finite() {
                m.serialize_entry(k, v)?;
            } else if v.is_nan() {
                m.serialize_entry(k, "nan")?;
            } else if *v > 0.0 {
                m.serialize_entry(k, "inf")?;
            } else {
                m.serialize_entry(k, "-inf")?;
            }
        }
        m.end()
    }

    struct FloatOrWord(f64);

    impl<'de> Deserialize<'de> for FloatOrWord {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl Visitor<'_> for V {
                type Value = FloatOrWord;
                fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                    f.write_str("a number, `inf`, `-inf` or `nan`")
                }
                fn visit_f64<E: de::Error>(self, v: f64) -> Result<FloatOrWord, E> {
                    Ok(FloatOrWord(v))
                }
                fn visit_u64<E: de::Error>(self, v: u64) -> Result<FloatOrWord, E> {
                    Ok(FloatOrWord(v as f64))
                }
                fn visit_i64<E: de::Error>(self, v: i64) -> Result<FloatOrWord, E> {
                    Ok(FloatOrWord(v as f64))
                }
                fn visit_unit<E: de::Error>(self) -> Result<FloatOrWord, E> {
                    // What serde_json writes for a non-finite f64.
                    Ok(FloatOrWord(f64::NAN))
                }
                fn visit_str<E: de::Error>(self, v: &str) -> Result<FloatOrWord, E> {
                    match v {
                        "inf" => Ok(FloatOrWord(f64::INFINITY)),
                        "-inf" => Ok(FloatOrWord(f64::NEG_INFINITY)),
                        "nan" => Ok(FloatOrWord(f64::NAN)),
                        _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                    }
                }
            }
            d.deserialize_any(V)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<BTreeMap<String, f64>, D::Error> {
        let m = BTreeMap::<String, FloatOrWord>::deserialize(d)?;
        Ok(m.into_iter().map(|(k, v)| (k, v.0)).collect())
    }
}

/// What the parent's checks may change in a case, journaled after them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerdictRecord {
    pub name: String,
    pub outcome: Outcome,
    pub verdict: Verdict,
    #[serde(default)]
    pub expected: Option<Outcome>,
    #[serde(default)]
    pub attempts: Vec<Outcome>,
    #[serde(default)]
    pub message: String,
    #[serde(default)]
    pub notes: Vec<String>,
    #[serde(default)]
    pub equivalence: Option<Equivalence>,
    #[serde(default)]
    pub images: CaseImages,
}

impl VerdictRecord {
    pub fn of(c: &CaseResult) -> VerdictRecord {
        VerdictRecord {
            name: c.name.clone(),
            outcome: c.outcome,
            verdict: c.verdict,
            expected: c.expected,
            attempts: c.attempts.clone(),
            message: c.message.clone(),
            notes: c.notes.clone(),
            equivalence: c.equivalence.clone(),
            images: c.images.clone(),
        }
    }

    /// Applies the record to the attempt it judges.
    pub fn apply(self, c: &mut CaseResult) {
        c.outcome = self.outcome;
        c.verdict = self.verdict;
        c.expected = self.expected;
        c.attempts = self.attempts;
        c.message = self.message;
        c.notes = self.notes;
        c.equivalence = self.equivalence;
        c.images = self.images;
    }
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn rfc3339_known_instants() {
        let at = |s: u64, ms: u64| {
            format_rfc3339(UNIX_EPOCH + Duration::from_secs(s) + Duration::from_millis(ms))
        };
        assert_eq!(at(0, 0), "1970-01-01T00:00:00.000Z");
        assert_eq!(at(951_782_400, 5), "2000-02-29T00:00:00.005Z");
        assert_eq!(at(1_714_566_896, 789), "2024-05-01T12:34:56.789Z");
        assert_eq!(at(4_107_542_399, 999), "2100-02-28T23:59:59.999Z");
        assert_eq!(at(4_107_542_400, 0), "2100-03-01T00:00:00.000Z");
        // Before the epoch: clamped, not a panic.
        assert_eq!(
            format_rfc3339(UNIX_EPOCH - Duration::from_secs(5)),
            "1970-01-01T00:00:00.000Z"
        );
    }

    #[test]
    fn non_finite_metrics_round_trip() {
        let mut c = CaseResult::new("a/b", Outcome::Pass, Verdict::Pass);
        c.metrics.insert("psnr".into(), f64::INFINITY);
        c.metrics.insert("neg".into(), f64::NEG_INFINITY);
        c.metrics.insert("nan".into(), f64::NAN);
        c.metrics.insert("flip".into(), 0.25);
        let json = serde_json::to_string(&c).unwrap();
        let back: CaseResult = serde_json::from_str(&json).unwrap();
        assert_eq!(back.metrics["psnr"], f64::INFINITY);
        assert_eq!(back.metrics["neg"], f64::NEG_INFINITY);
        assert!(back.metrics["nan"].is_nan());
        assert_eq!(back.metrics["flip"], 0.25);
    }

    #[test]
    fn unknown_fields_and_missing_optional_fields_read() {
        let json =
            r#"{"name":"a/b","outcome":"fail","verdict":"regression","from_the_future":[1,2]}"#;
        let c: CaseResult = serde_json::from_str(json).unwrap();
        assert_eq!(c.outcome, Outcome::Fail);
        assert!(c.attempts.is_empty() && c.message.is_empty());
        let h: RunHeader = serde_json::from_str(r#"{"schema_version":1,"new":true}"#).unwrap();
        assert_eq!(h.schema_version, 1);
    }

    fn case(verdict: Verdict) -> CaseResult {
        CaseResult::new("x", Outcome::Fail, verdict)
    }

    #[test]
    fn counts_have_every_key() {
        let r = Results::new(
            RunHeader::new(),
            vec![case(Verdict::Regression), case(Verdict::ExpectedFail)],
            1.0,
        );
        let c = r.counts();
        assert_eq!(c.total, 2);
        assert_eq!(c.outcome(Outcome::Fail), 2);
        assert_eq!(c.outcome(Outcome::Pass), 0);
        assert_eq!(c.outcomes.len(), 5);
        assert_eq!(c.verdicts.len(), 7);
        assert_eq!(c.verdict(Verdict::Regression), 1);
    }

    #[test]
    fn name_components() {
        let name = "fault/wrong-image/front/1024x768/threads-4/msaa-8/pass-two-pass";
        let mut c = CaseResult::new(name, Outcome::Pass, Verdict::Pass);
        assert_eq!(c.fixture(), name, "no key: the whole name");
        c.key = CaseKey::from_legacy_name(name);
        assert_eq!(
            c.key,
            Some(CaseKey::new(
                "fault/wrong-image",
                "front",
                [1024, 768],
                4,
                8,
                "two-pass"
            ))
        );
        assert_eq!(c.fixture(), "fault/wrong-image");
        assert_eq!(c.pass_config(), Some("two-pass"));
        for not_a_case in [
            "a",
            "box/front/1x1",
            "m/v/axb/threads-1/msaa-1/pass-x",
            "/v/1x1/threads-1/msaa-1/pass-x",
        ] {
            assert_eq!(CaseKey::from_legacy_name(not_a_case), None, "{not_a_case}");
        }
    }
}
