//! Tests of the results files: snapshots of the writers, the journal's
//! crash safety, atomic writes, loading and merging.

use super::*;
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use vkgate_schema::*;

/// A folder under the system temp dir, removed when dropped.
pub(crate) struct TempDir(PathBuf);

impl TempDir {
    pub(crate) fn new(tag: &str) -> TempDir {
        static N: AtomicU32 = AtomicU32::new(0);
        let dir = std::env::temp_dir().join(format!(
            "vkgate-results-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    pub(crate) fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

pub(crate) fn header() -> RunHeader {
    let mut h = RunHeader::new();
    h.vkgate_version = "0.1.0".into();
    h.vkgate_commit = Some("0123456789abcdef0123456789abcdef01234567".into());
    h.started_at = "2024-05-01T12:00:00.000Z".into();
    h.suite = "fixtures/default.toml".into();
    h.filters = vec!["mask".into()];
    h.device = DeviceInfo {
        name: "llvmpipe (LLVM 17.0.6, 256 bits)".into(),
        uuid: "6d657361-3234-2e30-2e35-000000000000".replace('-', ""),
        driver: "lavapipe".into(),
        driver_id: 13,
        driver_version: "24.0.5".into(),
        api_version: "1.3.274".into(),
        vendor_id: 0x10005,
        device_id: 0,
        device_type: "cpu".into(),
    };
    h.validation = ValidationInfo {
        enabled: true,
        sync: false,
        layer_version: Some("1.3.275".into()),
    };
    h.host = HostInfo {
        cpu: "Test CPU".into(),
        cpu_features: String::new(),
        cores: 2,
        os: "linux".into(),
        hostname: "ci-runner-1".into(),
    };
    h.environment.insert(
        "VK_DRIVER_FILES".into(),
        "/usr/share/vulkan/icd.d/lvp_icd.json".into(),
    );
    h.expectations = ExpectationsInfo {
        device_folder: Some("ci/expectations/lavapipe".into()),
        found: true,
    };
    h
}

pub(crate) fn case(name: &str, outcome: Outcome, verdict: Verdict, message: &str) -> CaseResult {
    let mut c = CaseResult::new(name, outcome, verdict);
    c.key = CaseKey::from_legacy_name(name);
    c.message = message.into();
    c.duration_ms = 250.0;
    c
}

pub(crate) fn timed(mut c: CaseResult, loaded: u64, stored: u64, gpu_ms: f64) -> CaseResult {
    c.attachment_bytes = Some(AttachmentBytes::new(loaded, stored));
    c.timings = Some(CaseTimings {
        upload_ms: Some(1.5),
        record_ms: 2.0,
        primary_record_ms: 0.25,
        threads: vec![ThreadSpan::new("4242", "0x5581a0", 0, 8, 0.0, 1.75)],
        submit_ms: 0.125,
        wait_ms: 3.0,
        pool_reset_ms: 0.375,
        readback_ms: 0.5,
        compare_ms: 4.0,
        gpu_ms: Some(gpu_ms),
        gpu_segments: BTreeMap::from([("clear".into(), 0.5), ("pass".into(), gpu_ms - 0.5)]),
        cpu_utilisation: Some(1.5),
        samples: Some(Samples {
            gpu_ms: vec![gpu_ms, gpu_ms + 0.25],
            frame_ms: vec![9.0, 9.5],
            record_ms: vec![2.0, 2.25],
            ..Samples::default()
        }),
        stats: BTreeMap::from([("median".into(), gpu_ms)]),
    });
    c
}

const MIB: u64 = 1024 * 1024;

/// The small run the snapshots show: one case of each kind.
pub(crate) fn sample() -> Results {
    let mut fail = case(
        "mask/front/256x256/threads-4/msaa-4/pass-tiled",
        Outcome::Fail,
        Verdict::Regression,
        "image: 1234 pixels differ (FLIP mean 0.0312 > 0.01)",
    );
    fail.metrics.insert("differing_pixels".into(), 1234.0);
    fail.metrics.insert("flip_mean".into(), 0.0312);
    fail.attempts = vec![Outcome::Fail, Outcome::Fail];
    fail.images = CaseImages {
        picture: None,
        actual: Some("images/mask_front_256x256_threads-4_msaa-4_pass-tiled.actual.png".into()),
        reference: Some("images/mask_front_256x256_threads-4_msaa-4_pass-tiled.ref.png".into()),
        diff: Some("images/mask_front_256x256_threads-4_msaa-4_pass-tiled.diff.png".into()),
    };
    fail.equivalence = Some(Equivalence::new(
        "mask/front/256x256/threads-4/msaa-4/pass-baseline",
        1234,
        false,
    ));
    let fail = timed(fail, 0, MIB, 3.5);

    let mut crash = case(
        "mask/front/256x256/threads-8/msaa-1/pass-subpass",
        Outcome::Crash,
        Verdict::Regression,
        "worker died: signal 11 (SIGSEGV)",
    );
    crash.expected = Some(Outcome::Fail);
    let mut timeout = case(
        "mask/back/256x256/threads-1/msaa-1/pass-two-pass",
        Outcome::Timeout,
        Verdict::Regression,
        "no frame after 30 s",
    );
    timeout.attempts = vec![Outcome::Timeout];
    let mut expected_fail = case(
        "cube/front/256x256/threads-1/msaa-2/pass-load",
        Outcome::Fail,
        Verdict::ExpectedFail,
        "image: 12 pixels differ",
    );
    expected_fail.expected = Some(Outcome::Fail);
    let mut flake = case(
        "cube/front/256x256/threads-2/msaa-1/pass-baseline",
        Outcome::Fail,
        Verdict::Flake,
        "unstable: 3 pixels differ between repeats",
    );
    flake.attempts = vec![Outcome::Fail, Outcome::Pass];
    let flake = timed(flake, 2 * MIB, MIB, 2.0);
    let mut unexpected = case(
        "cube/side/256x256/threads-1/msaa-1/pass-dynamic",
        Outcome::Pass,
        Verdict::UnexpectedPass,
        "",
    );
    unexpected.expected = Some(Outcome::Fail);
    let mut pass = timed(
        case(
            "cube/front/256x256/threads-1/msaa-1/pass-tiled",
            Outcome::Pass,
            Verdict::Pass,
            "",
        ),
        0,
        MIB / 2,
        1.5,
    );
    pass.notes
        .push("lazily allocated memory not available: device-local used".into());
    let msaa8 = "msaa-8 not supported (sampleCounts lacks 8)";
    let mut cases = vec![
        pass,
        fail,
        crash,
        timeout,
        expected_fail,
        flake,
        unexpected,
        case(
            "cube/front/256x256/threads-1/msaa-8/pass-tiled",
            Outcome::Skip,
            Verdict::Skip,
            msaa8,
        ),
        case(
            "mask/front/256x256/threads-1/msaa-8/pass-tiled",
            Outcome::Skip,
            Verdict::Skip,
            msaa8,
        ),
        case(
            "mask/front/256x256/threads-1/msaa-1/pass-dynamic",
            Outcome::Skip,
            Verdict::Skip,
            "VK_KHR_dynamic_rendering not supported",
        ),
    ];
    for c in &mut cases {
        c.duration_ms = 250.0;
    }
    let mut r = Results::new(header(), cases, 12_345.0);
    r.harness_ms = Some(382.0);
    r
}

// ---- results.json -----------------------------------------

#[test]
fn results_json_round_trip() {
    let dir = TempDir::new("json");
    let r = sample();
    write_results(dir.path(), &r).unwrap();
    assert_eq!(load_results(dir.path()).unwrap(), r);
}

#[test]
fn atomic_write_failure_names_the_file_and_cleans_up() {
    let dir = TempDir::new("atomic-fail");
    // The target is a non-empty folder: the rename must fail.
    let target = dir.path().join("results.json");
    fs::create_dir_all(target.join("x")).unwrap();
    let err = write_atomic(&target, b"{}").unwrap_err();
    assert!(err.to_string().contains("results.json"), "{err}");
    let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1, "temp file left behind");
}

#[test]
fn load_rebuilds_from_the_journal_when_results_json_is_missing() {
    let dir = TempDir::new("rebuild");
    let r = sample();
    let journal = Journal::create(dir.path(), &r.header).unwrap();
    for c in &r.cases {
        journal.append(c).unwrap();
    }
    let loaded = load_results(dir.path()).unwrap();
    assert!(loaded.partial);
    assert_eq!(loaded.header, r.header);
    assert_eq!(loaded.cases, r.cases);
    // Once results.json exists, it wins.
    write_results(dir.path(), &r).unwrap();
    assert!(!load_results(dir.path()).unwrap().partial);
}

#[test]
fn load_errors_name_the_file() {
    let dir = TempDir::new("load-err");
    let err = load_results(dir.path()).unwrap_err();
    assert!(matches!(err, ResultsError::NoResults { .. }));
    assert!(err.to_string().contains("neither results.json"), "{err}");

    fs::write(dir.path().join(RESULTS_FILE), "{\"header\": 3").unwrap();
    let err = load_results(dir.path()).unwrap_err();
    assert!(
        matches!(err, ResultsError::Parse { line: 1, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("results.json"), "{err}");
    assert_eq!(err.path(), dir.path().join(RESULTS_FILE));
}

// ---- journal --------------------------------------------------------------

fn write_journal(dir: &Path, cases: &[CaseResult]) -> PathBuf {
    let journal = Journal::create(dir, &header()).unwrap();
    for c in cases {
        journal.append(c).unwrap();
    }
    journal.path().to_owned()
}

fn append_raw(path: &Path, bytes: &[u8]) {
    let mut f = fs::OpenOptions::new().append(true).open(path).unwrap();
    f.write_all(bytes).unwrap();
}

#[test]
fn journal_round_trip() {
    let dir = TempDir::new("journal");
    let cases = sample().cases;
    let path = write_journal(dir.path(), &cases);
    let text = fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), cases.len() + 1);
    assert!(text.starts_with("{\"header\":"));
    let (h, read, warnings) = read_journal(&path).unwrap();
    assert_eq!(h, header());
    assert_eq!(read, cases);
    assert!(warnings.is_empty());
}

/// What a SIGKILL mid-write leaves: N whole lines, then part of one.
#[test]
fn sigkill_mid_line_keeps_every_finished_case() {
    let dir = TempDir::new("sigkill");
    let cases = sample().cases;
    let path = write_journal(dir.path(), &cases[..4]);
    let line = serde_json::to_string(&serde_json::json!({ "case": &cases[4] })).unwrap();
    for cut in [1, line.len() / 2, line.len() - 1] {
        let copy = dir.path().join(format!("cut-{cut}.jsonl"));
        fs::copy(&path, &copy).unwrap();
        append_raw(&copy, &line.as_bytes()[..cut]);
        let (_, read, warnings) = read_journal(&copy).unwrap();
        assert_eq!(read, cases[..4], "cut at {cut}");
        assert!(warnings.truncated(), "cut at {cut}");
        assert!(
            warnings.warnings[0].to_string().contains("line 6"),
            "{warnings:?}"
        );
    }
}

#[test]
fn truncated_last_line_with_bad_utf8_is_dropped() {
    let dir = TempDir::new("utf8");
    let cases = sample().cases;
    let path = write_journal(dir.path(), &cases[..2]);
    // A multi-byte character cut in half.
    append_raw(
        &path,
        "{\"case\":{\"name\":\"é".as_bytes().split_last().unwrap().1,
    );
    let (_, read, warnings) = read_journal(&path).unwrap();
    assert_eq!(read.len(), 2);
    assert!(warnings.truncated());
}

#[test]
fn a_torn_line_in_the_middle_is_dropped_naming_its_offset_and_the_rest_kept() {
    // What a brief disk-full used to leave: half a record, then whole ones.
    let dir = TempDir::new("garbage");
    let cases = sample().cases;
    let path = write_journal(dir.path(), &cases[..2]);
    let offset = std::fs::metadata(&path).unwrap().len() as usize;
    append_raw(&path, b"{\"case\":{\"name\":\"torn\n");
    let mut rest = serde_json::to_string(&serde_json::json!({ "case": &cases[2] })).unwrap();
    rest.push('\n');
    append_raw(&path, rest.as_bytes());
    let (_, read, warnings) = read_journal(&path).unwrap();
    assert_eq!(read.len(), 3, "the record after the torn one is kept");
    let said = warnings.warnings[0].to_string();
    assert!(
        said.contains("results.jsonl")
            && said.contains("line 4")
            && said.contains(&format!("byte {offset}")),
        "{said}"
    );
}

/// A write error names the OS error (a full disk: ENOSPC).
#[cfg(target_os = "linux")]
#[test]
fn a_failed_append_names_the_os_error() {
    let full = Journal::over_file_for_tests(
        std::path::Path::new("/dev/full"),
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap(),
    );
    let err = full.append(&sample().cases[0]).unwrap_err();
    let source = std::error::Error::source(&err)
        .map(|s| s.to_string())
        .unwrap_or_default();
    assert!(err.to_string().contains("/dev/full"), "{err}");
    assert!(source.contains("No space left on device"), "{source}");
}

#[test]
fn missing_header_is_an_error() {
    let dir = TempDir::new("no-header");
    let path = dir.path().join(JOURNAL_FILE);
    let c = serde_json::json!({ "case": case("a/b", Outcome::Pass, Verdict::Pass, "") });
    fs::write(&path, format!("{c}\n")).unwrap();
    let err = read_journal(&path).unwrap_err();
    assert!(matches!(err, ResultsError::MissingHeader { .. }), "{err:?}");
    assert!(err.to_string().contains("line 1 is a case"), "{err}");

    fs::write(&path, "").unwrap();
    let err = read_journal(&path).unwrap_err();
    assert!(err.to_string().contains("empty"), "{err}");

    // Killed while writing the header itself.
    fs::write(&path, "{\"header\":{\"schema_ver").unwrap();
    let err = read_journal(&path).unwrap_err();
    assert!(matches!(err, ResultsError::MissingHeader { .. }), "{err:?}");
}

#[test]
fn second_header_is_an_error() {
    let dir = TempDir::new("two-headers");
    let path = write_journal(dir.path(), &[]);
    let line = serde_json::to_string(&serde_json::json!({ "header": header() })).unwrap();
    append_raw(&path, format!("{line}\n{line}\n").as_bytes());
    let err = read_journal(&path).unwrap_err();
    assert!(
        matches!(err, ResultsError::SecondHeader { line: 2, .. }),
        "{err:?}"
    );
}

#[test]
fn a_case_appended_twice_keeps_the_last() {
    let dir = TempDir::new("dupe");
    let first = case("a/x", Outcome::Fail, Verdict::Regression, "first");
    let other = case("a/y", Outcome::Pass, Verdict::Pass, "");
    let rerun = case("a/x", Outcome::Pass, Verdict::Flake, "second");
    let path = write_journal(dir.path(), &[first, other.clone(), rerun.clone()]);
    let (_, read, warnings) = read_journal(&path).unwrap();
    assert_eq!(read, [rerun, other]);
    assert_eq!(
        warnings.warnings,
        [JournalWarning::DuplicateCase {
            name: "a/x".into(),
            lines: vec![2, 4]
        }]
    );
}

#[test]
fn journal_tolerates_blank_lines_and_unknown_fields() {
    let dir = TempDir::new("blank");
    let path = write_journal(dir.path(), &[]);
    append_raw(
        &path,
        b"\n{\"case\":{\"name\":\"a/b\",\"outcome\":\"pass\",\"verdict\":\"pass\",\"new_field\":1}}\n\n",
    );
    let (_, read, warnings) = read_journal(&path).unwrap();
    assert_eq!(read.len(), 1);
    assert!(warnings.is_empty());
}

#[test]
fn journal_skips_record_kinds_it_does_not_know() {
    let dir = TempDir::new("unknown-kind");
    let path = write_journal(dir.path(), &[]);
    append_raw(&path, b"{\"progress\":{\"done\":3}}\n");
    append_raw(
        &path,
        b"{\"case\":{\"name\":\"a/b\",\"outcome\":\"pass\",\"verdict\":\"pass\"}}\n",
    );
    let (_, read, _) = read_journal(&path).unwrap();
    assert_eq!(read.len(), 1);
}

/// A new run into an old run's folder, interrupted: what loads is the new
/// run's journal, never the old run's results.
#[test]
fn new_journal_removes_stale_final_files() {
    let dir = TempDir::new("stale");
    write_results(dir.path(), &sample()).unwrap();
    for name in [JUNIT_FILE, SUMMARY_FILE, FAILURES_FILE] {
        fs::write(dir.path().join(name), "an earlier run's").unwrap();
    }
    let journal = Journal::create(dir.path(), &header()).unwrap();
    journal
        .append(&case("new/case", Outcome::Pass, Verdict::Pass, ""))
        .unwrap();
    for name in [RESULTS_FILE, JUNIT_FILE, SUMMARY_FILE, FAILURES_FILE] {
        assert!(!dir.path().join(name).exists(), "{name} left");
    }
    let loaded = load_results(dir.path()).unwrap();
    assert!(loaded.partial);
    assert_eq!(loaded.cases.len(), 1);
}

// ---- merge ----------------------------------------------------------------

fn shard(i: u32, names: &[&str], wall_ms: f64) -> Results {
    let mut h = header();
    h.shard = Some((i, 2));
    h.started_at = format!("2024-05-01T12:00:0{i}.000Z");
    let cases = names
        .iter()
        .map(|n| case(n, Outcome::Pass, Verdict::Pass, ""))
        .collect();
    let mut r = Results::new(h, cases, wall_ms);
    r.harness_ms = Some(wall_ms / 10.0);
    r
}

#[test]
fn merge_unions_sorted_cases() {
    let merged = merge(vec![
        shard(2, &["b/2", "a/1"], 100.0),
        shard(1, &["c/3"], 300.0),
    ])
    .unwrap();
    let names: Vec<&str> = merged.cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["a/1", "b/2", "c/3"]);
    assert_eq!(merged.wall_ms, 300.0);
    assert_eq!(merged.harness_ms, Some(30.0));
    assert_eq!(merged.header.shard, None);
    assert_eq!(merged.header.started_at, "2024-05-01T12:00:01.000Z");
    assert_eq!(merged.counts().verdict(Verdict::Pass), 3);
}

#[test]
fn merge_errors() {
    assert_eq!(merge(vec![]).unwrap_err(), MergeError::NoRuns);

    let err = merge(vec![shard(1, &["a/1"], 1.0), shard(2, &["a/1"], 1.0)]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "case `a/1` is in both run 1 (shard 1/2) and run 2 (shard 2/2)"
    );

    let mut other = shard(2, &["b/1"], 1.0);
    other.header.device.uuid = "ffff".into();
    let err = merge(vec![shard(1, &["a/1"], 1.0), other]).unwrap_err();
    assert!(
        err.to_string().starts_with("runs disagree on device uuid"),
        "{err}"
    );
    assert!(err.to_string().contains("`ffff`"), "{err}");

    let mut other = shard(2, &["b/1"], 1.0);
    other.header.device.driver_version = "24.1.0".into();
    let err = merge_labelled(vec![
        ("out/shard-1".into(), shard(1, &["a/1"], 1.0)),
        ("out/shard-2".into(), other),
    ])
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "runs disagree on driver version: out/shard-1 has `24.0.5`, out/shard-2 has `24.1.0`"
    );

    let mut other = shard(2, &["b/1"], 1.0);
    other.header.validation.enabled = false;
    let err = merge(vec![shard(1, &["a/1"], 1.0), other]).unwrap_err();
    assert!(matches!(
        err,
        MergeError::Mismatch {
            field: "validation",
            ..
        }
    ));
}

// ---- property: any cases survive the journal ------------------------------

/// Floats as the runner makes them (microsecond precision), which JSON
/// carries exactly; non-finite metrics are covered by a schema test.
fn millis() -> impl Strategy<Value = f64> {
    (0u64..10_000_000_000).prop_map(|us| us as f64 / 1000.0)
}

fn outcome() -> impl Strategy<Value = Outcome> {
    prop::sample::select(Outcome::ALL.to_vec())
}

fn verdict() -> impl Strategy<Value = Verdict> {
    prop::sample::select(VERDICTS.to_vec())
}

fn timings() -> impl Strategy<Value = CaseTimings> {
    (
        millis(),
        prop::option::of(millis()),
        prop::collection::vec((".{0,8}", 0u32..64, 0u32..64, millis(), millis()), 0..4),
        prop::collection::btree_map("[a-z]{1,6}", millis(), 0..4),
        prop::option::of(prop::collection::vec(millis(), 0..6)),
    )
        .prop_map(|(record, gpu, threads, segments, samples)| CaseTimings {
            record_ms: record,
            gpu_ms: gpu,
            threads: threads
                .into_iter()
                .map(|(t, first, n, s, e)| ThreadSpan::new(t.clone(), t, first, n, s, e))
                .collect(),
            gpu_segments: segments.clone(),
            samples: samples.map(|s| Samples {
                gpu_ms: s.clone(),
                frame_ms: s.clone(),
                record_ms: s,
                ..Samples::default()
            }),
            stats: segments,
            ..CaseTimings::default()
        })
}

fn case_result() -> impl Strategy<Value = CaseResult> {
    (
        (
            "\\PC{1,40}",
            outcome(),
            verdict(),
            prop::option::of(outcome()),
        ),
        (
            "\\PC{0,40}",
            prop::collection::vec(outcome(), 0..4),
            millis(),
        ),
        prop::collection::btree_map("\\PC{1,10}", millis(), 0..4),
        prop::option::of(timings()),
        prop::option::of((any::<u64>(), any::<u64>())),
        prop::collection::vec("\\PC{0,20}", 0..3),
        prop::option::of(("\\PC{0,10}", any::<u64>(), any::<bool>())),
    )
        .prop_map(
            |(
                (name, o, v, expected),
                (message, attempts, duration),
                metrics,
                timings,
                bytes,
                notes,
                eq,
            )| {
                let mut c = CaseResult::new(name, o, v);
                c.key = CaseKey::from_legacy_name(&c.name);
                c.expected = expected;
                c.message = message;
                c.attempts = attempts;
                c.duration_ms = duration;
                c.metrics = metrics;
                c.timings = timings;
                c.attachment_bytes = bytes.map(|(l, s)| AttachmentBytes::new(l, s));
                c.notes = notes;
                c.images.actual = Some(format!("images/{}.png", c.name.len()));
                c.equivalence = eq.map(|(a, d, p)| Equivalence::new(a, d, p));
                c
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn any_cases_round_trip_through_the_journal(cases in prop::collection::vec(case_result(), 0..8)) {
        // Names must be unique: a repeated name is a rerun, and the last wins.
        let mut unique: Vec<CaseResult> = Vec::new();
        for c in cases {
            if let Some(i) = unique.iter().position(|u| u.name == c.name) {
                unique[i] = c;
            } else {
                unique.push(c);
            }
        }
        let dir = TempDir::new("prop");
        let journal = Journal::create(dir.path(), &header()).unwrap();
        for c in &unique {
            journal.append(c).unwrap();
        }
        let (h, read, _) = read_journal(journal.path()).unwrap();
        prop_assert_eq!(h, header());
        prop_assert_eq!(read, unique);
    }
}
