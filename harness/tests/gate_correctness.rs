//! The gate's own correctness, end to end on the default device (lavapipe
//! in CI): each test guards one way a verdict went wrong before (a filter
//! that matched nothing passed; bounds bypassed the expectations; the
//! journal and results.json disagreed; `render CASE` drew another picture
//! than the run; a cached scene's upload was charged to the next case;
//! equivalence groups split between shards were never compared; a closed
//! pipe panicked).

mod common;

use common::{case, command, results, root, stderr, tmp, vkgate, Env};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use vkgate_schema::{Outcome, Verdict};

/// A one-fixture suite of the box at 64x64 (its references are blessed
/// under `box/`), with extra manifest text appended.
fn box_suite(dir: &Path, extra: &str) -> PathBuf {
    let mesh = root().join("fixtures/box/glTF/BoxTextured.gltf");
    let text = format!(
        r#"description = "gate-correctness test suite"
[defaults]
timeout = "20s"
threads = [1, 2]
msaa = [1]
passes = ["tiled", "baseline"]
resolutions = ["256x256"]
compare = {{ method = "threshold", channel = 3, max_failing_pixels = 16, allow_shift = true, max_shifted_fraction = 0.02 }}

[[fixture]]
name = "box"
mesh = "{}"
[[fixture.view]]
name = "front"
framed = {{ yaw = 30.0, pitch = 25.0 }}
{extra}"#,
        mesh.display()
    );
    let path = dir.join("suite.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_selection_that_matches_nothing_is_an_error_not_a_pass() {
    for cmd in ["list", "run"] {
        let out = tmp(&format!("empty-{cmd}"));
        let o = match cmd {
            "run" => vkgate(&[cmd, "nosuchthing", "--out", out.to_str().unwrap()]),
            _ => vkgate(&[cmd, "nosuchthing"]),
        };
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("no case matches nosuchthing"),
            "{cmd}: {}",
            stderr(&o)
        );
        assert!(!out.join("results.json").exists(), "{cmd} wrote results");
    }
    let o = vkgate(&["list", "nosuchthing", "--allow-empty"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // An empty shard is not an error, but it is said.
    let o = vkgate(&[
        "list",
        "fixtures/faults.toml",
        "--exact",
        "box/front/128x128/threads-1/msaa-1/pass-tiled",
        "--shard",
        "count:2/2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds no case"), "{}", stderr(&o));
}

#[test]
fn a_gated_bound_goes_through_the_expectations_and_the_journal_replays_to_results_json() {
    let dir = tmp("bounds");
    // A bound no frame can meet: 1 microsecond.
    let suite = box_suite(
        &dir,
        r#"
[[bound]]
metric = "frame"
case = { threads = 2 }
at_most = "1us"
reason = "impossible on purpose: the gate must fail it"
"#,
    );
    let slow = "box/front/256x256/threads-2/msaa-1/pass-tiled";
    let expectations = dir.join("expectations");
    std::fs::create_dir_all(expectations.join("lavapipe")).unwrap();
    std::fs::write(
        expectations.join("lavapipe/fails.csv"),
        "# the impossible bound of this test\nbox/front/256x256/threads-2/.*,fail\n",
    )
    .unwrap();
    let out = dir.join("run");
    let o = vkgate(&[
        "run",
        suite.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-validation",
        "--gate-timing",
        "--repeat",
        "3",
        "--device",
        "lavapipe",
        "--expectations",
        expectations.to_str().unwrap(),
    ]);
    let r = results(&out);
    let c = case(&r, slow);
    assert_eq!(c.outcome, Outcome::Fail, "{c:?}");
    assert!(c.message.starts_with("timing: "), "{c:?}");
    // fails.csv lists it: the bound's failure is expected, not a regression.
    assert_eq!(c.verdict, Verdict::ExpectedFail, "{c:?}");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // results.jsonl replays to exactly results.json.
    let from_json = vkgate::results::load_results(&out).unwrap();
    let (_, replayed, warnings) =
        vkgate::results::read_journal(&out.join("results.jsonl")).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(replayed, from_json.cases);
}

#[test]
fn render_case_draws_the_runs_picture_for_a_case_of_every_suite() {
    for (suite, name) in [
        (
            "fixtures/default.toml",
            "mask/front/256x256/threads-2/msaa-4/pass-two-pass",
        ),
        (
            "fixtures/faults.toml",
            "fault/wrong-image/front/128x128/threads-2/msaa-1/pass-tiled",
        ),
        (
            "fixtures/bench.toml",
            "grid/top/512x512/threads-2/msaa-1/pass-tiled",
        ),
    ] {
        let out = tmp(&format!("render-{}", name.split('/').next().unwrap()));
        let run = out.join("run");
        let o = vkgate(&[
            "run",
            suite,
            "--exact",
            name,
            "--out",
            run.to_str().unwrap(),
            "--no-validation",
        ]);
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "{name}: {}",
            stderr(&o)
        );
        let png = out.join("render.png");
        let o = vkgate(&[
            "render",
            name,
            "--suite",
            suite,
            "--out",
            png.to_str().unwrap(),
            "--no-validation",
        ]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let ran = image::open(run.join("pictures").join(format!("{name}.png")))
            .unwrap()
            .to_rgba8();
        let rendered = image::open(&png).unwrap().to_rgba8();
        assert!(ran == rendered, "{name}: render CASE drew another picture");
    }
}

#[test]
fn upload_time_belongs_only_to_the_case_that_loaded_the_scene() {
    let dir = tmp("upload");
    let suite = box_suite(&dir, "");
    let out = dir.join("run");
    let o = vkgate(&[
        "run",
        suite.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-validation",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = results(&out);
    let uploads: Vec<bool> = r
        .cases
        .iter()
        .map(|c| c.timings.as_ref().is_some_and(|t| t.upload_ms.is_some()))
        .collect();
    // One worker, one scene: only the first case uploaded it.
    assert_eq!(uploads, [true, false, false, false], "{r:?}");
}

/// Shards of one run, one of whose pictures is replaced afterwards by a
/// different one (as a driver that drew differently on one worker would
/// leave it): each shard alone is consistent, the merge is not.
#[test]
fn merge_compares_equivalence_groups_split_between_shards() {
    let dir = tmp("merge");
    let suite = box_suite(&dir, "");
    let mut shards = vec![];
    for i in 1..=2 {
        let out = dir.join(format!("shard{i}"));
        let o = vkgate(&[
            "run",
            suite.to_str().unwrap(),
            "--shard",
            &format!("count:{i}/2"),
            "--out",
            out.to_str().unwrap(),
            "--no-validation",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        shards.push(out);
    }
    // threads-2/baseline is in shard 2 (round robin), its anchor
    // threads-1/tiled in shard 1.
    let victim = "box/front/256x256/threads-2/msaa-1/pass-baseline";
    let path = shards[1].join("results.json");
    let mut r: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let cases = r["cases"].as_array_mut().unwrap();
    let c = cases
        .iter_mut()
        .find(|c| c["name"] == victim)
        .expect("victim in shard 2");
    let png = shards[1].join(c["images"]["picture"].as_str().unwrap());
    let mut img = image::open(&png).unwrap().to_rgba8();
    for x in 0..10 {
        img.put_pixel(x, 0, image::Rgba([255, 0, 255, 255]));
    }
    img.save(&png).unwrap();
    c["picture_digest"] = Value::from("0000000000000000-256x256");
    std::fs::write(&path, serde_json::to_string(&r).unwrap()).unwrap();

    let merged = dir.join("merged");
    let o = vkgate(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let r = results(&merged);
    let c = case(&r, victim);
    assert_eq!(c.outcome, Outcome::Fail);
    assert_eq!(c.verdict, Verdict::Regression);
    assert_eq!(
        c.equivalence.as_ref().map(|e| e.differing_pixels),
        Some(10),
        "{c:?}"
    );
    assert!(merged.join(c.images.diff.as_deref().unwrap()).is_file());
    assert!(merged.join("report.html").is_file());
}

#[test]
fn a_closed_pipe_ends_list_run_and_report_quietly() {
    let dir = tmp("pipe");
    let suite = box_suite(&dir, "");
    let out = dir.join("run");
    for args in [
        vec!["list", suite.to_str().unwrap()],
        vec![
            "run",
            suite.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-validation",
        ],
        vec!["report", out.to_str().unwrap(), out.to_str().unwrap()],
    ] {
        let mut child = command()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader went away, as `| head` does
        let o = child.wait_with_output().unwrap();
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "{args:?}: {:?} {}",
            o.status,
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
    }
    assert!(out.join("results.json").is_file());
}

/// A results.json of schema 1 (the faults suite as main wrote it before
/// case keys; kept in tests/data): `report` and `merge` still read it, and
/// every case gets its key back from its name.
#[test]
fn report_and_merge_read_a_schema_1_run() {
    let dir = tmp("schema1");
    let run = dir.join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::copy(
        root().join("harness/tests/data/schema1-run/results.json"),
        run.join("results.json"),
    )
    .unwrap();
    let loaded = vkgate::results::load_results(&run).unwrap();
    assert_eq!(loaded.header.schema_version, 1);
    assert!(loaded.cases.iter().all(|c| c.key.is_some()));
    let wrong = loaded
        .cases
        .iter()
        .find(|c| c.name.starts_with("fault/wrong-image/"))
        .unwrap();
    assert_eq!(wrong.fixture(), "fault/wrong-image");
    // The faults are regressions: exit 1, never a read error (2).
    let o = vkgate(&["report", run.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let merged = dir.join("merged");
    let o = vkgate(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        run.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(results(&merged).cases.len(), 12);
}

/// The mask (196 draws) with a comparison so loose that only the
/// equivalence check can fail a case.
fn loose_mask_suite(dir: &Path) -> PathBuf {
    let mesh = root().join("fixtures/mask/mask.gltf");
    let text = format!(
        r#"description = "equivalence test suite"
[defaults]
timeout = "30s"
threads = [1, 2]
msaa = [1]
passes = ["tiled", "baseline"]
resolutions = ["256x256"]
# Every pixel within tolerance: the reference cannot fail a case here.
compare = {{ method = "threshold", channel = 255, max_failing_pixels = 0 }}

[[fixture]]
name = "mask"
mesh = "{}"
[[fixture.view]]
name = "front"
framed = {{ yaw = 0.0, pitch = 10.0 }}
"#,
        mesh.display()
    );
    let path = dir.join("suite.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_dropped_secondary_fails_equivalence_across_thread_counts_and_the_journal_replays() {
    let dir = tmp("dropped");
    let suite = loose_mask_suite(&dir);
    let out = dir.join("run");
    let o = vkgate(&[
        "run",
        suite.to_str().unwrap(),
        "--inject",
        "drop-secondary",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let r = results(&out);
    for c in &r.cases {
        if c.name.contains("/threads-1/") {
            assert_eq!(c.outcome, Outcome::Pass, "{c:?}");
            continue;
        }
        // One thread draws right; the second thread's draws are missing.
        assert_eq!(c.outcome, Outcome::Fail, "{c:?}");
        assert_eq!(c.verdict, Verdict::Regression, "{c:?}");
        let msg = &c.message;
        assert!(
            msg.starts_with("equivalence: ")
                && msg.contains("mask/front/256x256/threads-1/msaa-1/pass-tiled"),
            "{msg}"
        );
        assert!(
            c.equivalence.as_ref().unwrap().differing_pixels > 100,
            "{c:?}"
        );
        assert!(out.join(c.images.diff.as_deref().unwrap()).is_file());
    }
    let from_json = vkgate::results::load_results(&out).unwrap();
    let (_, replayed, _) = vkgate::results::read_journal(&out.join("results.jsonl")).unwrap();
    assert_eq!(replayed, from_json.cases);
}

#[test]
fn a_gpu_hang_is_reported_by_the_worker_within_the_timeout_a_host_hang_is_killed() {
    let out = tmp("hangs");
    let start = std::time::Instant::now();
    let o = vkgate(&[
        "run",
        "fixtures/faults.toml",
        "re:^fault/(gpu-)?hang/.*threads-1/",
        "--timeout",
        "1s",
        "--reruns",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let r = results(&out);
    let gpu = case(
        &r,
        "fault/gpu-hang/front/128x128/threads-1/msaa-1/pass-tiled",
    );
    assert_eq!(gpu.outcome, Outcome::Timeout, "{gpu:?}");
    // The worker's own frame wait gave up: --timeout reached it.
    assert!(gpu.message.starts_with("timed out waiting for"), "{gpu:?}");
    let host = case(&r, "fault/hang/front/128x128/threads-1/msaa-1/pass-tiled");
    assert_eq!(host.outcome, Outcome::Timeout, "{host:?}");
    assert!(host.message.contains("the worker was killed"), "{host:?}");
    // 1 s each plus the kill grace and worker start-ups, not the manifest's 3 s.
    assert!(
        start.elapsed() < std::time::Duration::from_secs(20),
        "{:?}",
        start.elapsed()
    );
}

#[test]
fn an_unknown_injection_is_a_usage_error_naming_it() {
    for cmd in [
        vec!["run", "--inject", "fast-gpu=3%"],
        vec![
            "render",
            "--mesh",
            "fixtures/box/glTF/BoxTextured.gltf",
            "--out",
            "/dev/null",
            "--inject",
            "fast-gpu=3%",
        ],
    ] {
        let o = vkgate(&cmd);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("--inject fast-gpu=3%: unknown kind"), "{err}");
    }
}

#[test]
fn render_warns_when_nothing_was_drawn() {
    let dir = tmp("nothing");
    let mesh = dir.join("line.obj");
    // Three collinear vertices: a triangle of no area covers no pixel.
    std::fs::write(&mesh, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let png = dir.join("line.png");
    let o = vkgate(&[
        "render",
        "--mesh",
        mesh.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: nothing was drawn"),
        "{}",
        stderr(&o)
    );
    let o = vkgate(&[
        "render",
        "--mesh",
        "fixtures/box/glTF/BoxTextured.gltf",
        "--out",
        dir.join("box.png").to_str().unwrap(),
    ]);
    assert!(!stderr(&o).contains("nothing was drawn"), "{}", stderr(&o));
}

#[test]
fn a_run_folder_is_owned_two_runs_cannot_share_it_and_foreign_folders_are_left_alone() {
    let dir = tmp("owned");
    let out = dir.join("run");
    // The first run hangs for its 3 s timeout: long enough to hold the folder.
    let mut first = command()
        .args([
            "run",
            "fixtures/faults.toml",
            "--exact",
            "fault/hang/front/128x128/threads-1/msaa-1/pass-tiled",
            "--reruns",
            "0",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let marker = out.join(".vkgate-run");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&marker).map_or(true, |s| s.trim().is_empty()) {
        assert!(
            start.elapsed().as_secs() < 20,
            "the first run never claimed {}",
            out.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = vkgate(&["run", "box/", "--force", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "in use by another vkgate run (pid {})",
            first.id()
        )),
        "{}",
        stderr(&o)
    );
    assert!(first.wait().unwrap().code() == Some(1));
    // Finished: an earlier run is replaced only with --force.
    let o = vkgate(&["run", "box/", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds an earlier run; --force replaces it"));
    // A folder of someone else's files is never written into.
    let foreign = dir.join("mine");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("summary.md"), "my notes").unwrap();
    let o = vkgate(&["run", "box/", "--force", "--out", foreign.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not a vkgate run folder"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(foreign.join("summary.md")).unwrap(),
        "my notes"
    );
}

#[test]
fn command_line_limits_match_the_manifests_and_fail_fast() {
    for (args, said) in [
        (
            vec!["run", "--timeout", "0s"],
            "--timeout 0s: invalid duration `0s`: must be greater than zero",
        ),
        (
            vec!["run", "--repeat", "100000"],
            "--repeat 100000: at most 1000",
        ),
        (
            vec![
                "render",
                "--mesh",
                "fixtures/box/glTF/BoxTextured.gltf",
                "--out",
                "/tmp/vkgate-limits-never-written.png",
                "--threads",
                "99999",
            ],
            "--threads 99999: between 1 and 64",
        ),
        (
            // A case fixes its threads: the flag is refused, not ignored.
            vec![
                "render",
                "box/front/256x256/threads-1/msaa-1/pass-tiled",
                "--out",
                "/tmp/vkgate-limits-never-written.png",
                "--threads",
                "99999",
            ],
            "--threads: a case's name fixes its threads, MSAA, pass and size",
        ),
    ] {
        let start = std::time::Instant::now();
        let o = vkgate(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(said), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
        assert!(
            start.elapsed().as_secs() < 10,
            "{args:?} took {:?}",
            start.elapsed()
        );
    }
}

/// Two runs started at the same instant into one new folder: exactly one
/// runs, and the other is always told the folder is in use, with the
/// winner's PID, never "not a run folder" or "an earlier run" (a lock on
/// the marker alone left those windows open: 9 of 40 pairs got one).
#[test]
fn two_runs_started_at_once_one_wins_the_other_is_told_in_use() {
    let dir = tmp("race");
    for i in 0..12 {
        let out = dir.join(format!("run-{i}"));
        let start = || {
            Env::QUIET_LOADER
                .command()
                .args([
                    "run",
                    "--exact",
                    "box/front/256x256/threads-1/msaa-1/pass-tiled",
                ])
                // Ten frames: the winner holds the folder long after the
                // loser has looked, however slowly the loser starts.
                .args(["--no-validation", "--repeat", "10", "--out"])
                .arg(&out)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (start(), start());
        let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let codes = (a.status.code(), b.status.code());
        let loser = match codes {
            (Some(0), Some(2)) => &b,
            (Some(2), Some(0)) => &a,
            other => panic!("pair {i}: exit statuses {other:?}"),
        };
        let said = String::from_utf8_lossy(&loser.stderr);
        let pid = std::fs::read_to_string(out.join(".vkgate-run")).unwrap();
        assert!(
            said.contains(&format!(
                "in use by another vkgate run (pid {})",
                pid.trim()
            )),
            "pair {i}: {said}"
        );
    }
}

/// A run that regresses only in time (its frames three times as slow as
/// three identical base runs'): `report NEW BASE…` exits 1, and summary.md,
/// report.html and junit.xml say the same, naming the timing.
#[test]
fn a_timing_regression_is_one_verdict_in_every_file() {
    let dir = tmp("one-verdict");
    let suite = box_suite(&dir, "");
    let base = dir.join("base");
    let o = vkgate(&[
        "run",
        suite.to_str().unwrap(),
        "--exact",
        "box/front/256x256/threads-1/msaa-1/pass-tiled",
        "--repeat",
        "5",
        "--no-validation",
        "--out",
        base.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let copy = |name: &str| {
        let to = dir.join(name);
        std::fs::create_dir_all(&to).unwrap();
        std::fs::copy(base.join("results.json"), to.join("results.json")).unwrap();
        to
    };
    let bases: Vec<PathBuf> = ["b1", "b2", "b3"].iter().map(|n| copy(n)).collect();
    let new = copy("new");
    let path = new.join("results.json");
    let mut r: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    for c in r["cases"].as_array_mut().unwrap() {
        let samples = &mut c["timings"]["samples"];
        for metric in ["frame_ms", "gpu_ms", "record_ms"] {
            if let Some(v) = samples[metric].as_array_mut() {
                for x in v.iter_mut() {
                    *x = Value::from(x.as_f64().unwrap() * 3.0);
                }
            }
        }
    }
    std::fs::write(&path, serde_json::to_string(&r).unwrap()).unwrap();
    let mut args = vec!["report", new.to_str().unwrap()];
    args.extend(bases.iter().map(|b| b.to_str().unwrap()));
    let o = vkgate(&args);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let summary = std::fs::read_to_string(new.join("summary.md")).unwrap();
    let title = summary.lines().next().unwrap();
    assert!(
        title.starts_with("# vkgate: failed: ") && title.contains("regressed against 3 base runs"),
        "{title}"
    );
    let html = std::fs::read_to_string(new.join("report.html")).unwrap();
    assert!(html.contains("<strong>FAILED</strong>"), "the banner");
    assert!(!html.contains("<strong>PASSED</strong>"));
    let junit = std::fs::read_to_string(new.join("junit.xml")).unwrap();
    assert!(junit.contains("type=\"timing\""), "{junit}");
    assert!(
        junit.contains("timing regressed against 3 base runs"),
        "{junit}"
    );
    // The same run against itself passes in every file.
    let same = copy("same");
    let mut args = vec!["report", same.to_str().unwrap()];
    args.extend(bases.iter().map(|b| b.to_str().unwrap()));
    let o = vkgate(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let summary = std::fs::read_to_string(same.join("summary.md")).unwrap();
    assert!(summary.starts_with("# vkgate: passed"), "{summary}");
    assert!(!std::fs::read_to_string(same.join("junit.xml"))
        .unwrap()
        .contains("<failure"));
}
