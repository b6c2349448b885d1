//! The `vkgate` binary end to end on the default device (lavapipe in CI):
//! the fault suite's classifications, a changed reference caught and
//! re-blessed, manifest errors as exit status 2, and interrupted runs that
//! keep every finished case.

mod common;

use common::{
    cases, command, copy_dir, notes, results, root, signal, stderr, tmp, tmp_outside_checkout,
    vkgate,
};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use vkgate_schema::{CaseResult, Outcome, Verdict};

#[test]
fn fault_suite_classifies_every_fault_and_passes_ordinary_cases() {
    let out = tmp("faults");
    let o = vkgate(&[
        "run",
        "fixtures/faults.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    // The faults are regressions against no expectations: exit 1, not 2.
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let cases = cases(&out);
    assert_eq!(cases.len(), 14);
    for c in &cases {
        let name = &c.name;
        let want = if name.starts_with("fault/crash/") {
            (Outcome::Crash, Verdict::Regression)
        } else if name.starts_with("fault/hang/") || name.starts_with("fault/gpu-hang/") {
            (Outcome::Timeout, Verdict::Regression)
        } else if name.starts_with("fault/flaky/") {
            (Outcome::Fail, Verdict::Flake)
        } else if name.starts_with("fault/device-lost/") {
            (Outcome::Crash, Verdict::Regression)
        } else if name.starts_with("fault/wrong-image/") {
            (Outcome::Fail, Verdict::Regression)
        } else {
            (Outcome::Pass, Verdict::Pass)
        };
        assert_eq!((c.outcome, c.verdict), want, "{name}: {}", c.message);
    }
    let wrong = cases
        .iter()
        .find(|c| c.name.starts_with("fault/wrong-image/"))
        .unwrap();
    let images = &wrong.images;
    for (img, rel) in [
        ("actual", &images.actual),
        ("reference", &images.reference),
        ("diff", &images.diff),
    ] {
        let rel = rel.as_deref().unwrap_or_else(|| panic!("no {img} image"));
        assert!(out.join(rel).is_file(), "{img} image missing");
    }
    for f in [
        "results.jsonl",
        "junit.xml",
        "summary.md",
        "failures.csv",
        "report.html",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("failures.csv")).unwrap();
    assert!(
        csv.contains("fault/crash/front/128x128/threads-1/msaa-1/pass-tiled,crash"),
        "{csv}"
    );
}

#[test]
fn a_changed_reference_fails_exactly_its_cases_and_blessing_restores_a_pass() {
    let refs = tmp("refs");
    copy_dir(&root().join("reference-images"), &refs);
    // The reference is this machine's own 4x box picture with a 5x8 block
    // changed, more than the 16 failing pixels the box's tolerance allows.
    // (This machine's, not the committed one: lavapipe's pictures differ by
    // one step in a few hundred pixels between host CPUs, which the
    // envelopes allow and bless counts.)
    let base = tmp("changed-base");
    let o = vkgate(&[
        "run",
        "box/front/256x256/threads-1/msaa-4/pass-tiled",
        "--exact",
        "--out",
        base.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let file = refs.join("box/front/256x256/msaa-4.png");
    let mut img = image::open(base.join("actual/box/front/256x256/msaa-4.png"))
        .unwrap()
        .to_rgba8();
    for x in 100..105 {
        for y in 120..128 {
            img.put_pixel(x, y, image::Rgba([255, 0, 255, 255]));
        }
    }
    img.save(&file).unwrap();
    let out = tmp("changed");
    let args = [
        "run",
        "box/",
        "--references",
        refs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let o = vkgate(&args);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let cases = cases(&out);
    let failed: Vec<&str> = cases
        .iter()
        .filter(|c| c.outcome == Outcome::Fail)
        .map(|c| c.name.as_str())
        .collect();
    // Every plain-picture case at MSAA 4 shares that file: 4 thread counts x 5 passes.
    assert_eq!(failed.len(), 20, "{failed:#?}");
    assert!(failed.iter().all(|n| n.starts_with("box/front/256x256/")
        && n.contains("/msaa-4/")
        && !n.contains("two-pass")
        && !n.contains("subpass")));
    for f in &failed {
        let dir = out.join("artifacts").join(f);
        for img in ["actual.png", "reference.png", "diff.png"] {
            assert!(dir.join(img).is_file(), "{f}: {img}");
        }
    }
    let o = vkgate(&[
        "bless",
        out.to_str().unwrap(),
        "--references",
        refs.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("box/front/256x256/msaa-4.png: changed: 40 pixels"),
        "{said}"
    );
    let sidecar = std::fs::read_to_string(refs.join("box/front/256x256/msaa-4.png.json")).unwrap();
    assert!(
        sidecar.contains("\"driver\"")
            && sidecar.contains("vkgate_commit")
            && sidecar.contains("\"host_cpu_features\""),
        "{sidecar}"
    );
    // Bless says which envelopes are now stale (all of them where this
    // machine's pictures differ from the committed ones); rebuild them as
    // it tells.
    let o = vkgate(&["envelope", "box/", "--references", refs.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = tmp("changed-again");
    let o = vkgate(&[
        "run",
        "box/",
        "--references",
        refs.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The header tells the two runs apart by what they read: the same
    // manifest, references that bless changed.
    let (before, after) = (results(&out).header, results(&again).header);
    let manifest = std::fs::read(root().join("fixtures/default.toml")).unwrap();
    let manifest_digest = format!("blake3:{}", blake3::hash(&manifest).to_hex());
    assert_eq!(
        before.suite_digest.as_deref(),
        Some(manifest_digest.as_str())
    );
    assert_eq!(
        after.suite_digest.as_deref(),
        Some(manifest_digest.as_str())
    );
    let refs_before = before.references_digest.as_deref().unwrap();
    assert!(refs_before.starts_with("blake3:"));
    assert_ne!(refs_before, after.references_digest.as_deref().unwrap());
    assert_eq!(before.planned_cases, Some(112));
}

/// The default suite compared by threshold (overrides are for suites that
/// compare against a picture; an envelope is built only on the canonical
/// device), with absolute mesh paths so that it can live in a temporary
/// folder.
fn threshold_suite(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("fixtures/default.toml")).unwrap();
    let fixtures = root().join("fixtures");
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("compare = ") {
                "compare = { method = \"threshold\", channel = 3, max_failing_pixels = 16 }"
                    .to_string()
            } else if let Some(rest) = l.strip_prefix("mesh = \"") {
                format!("mesh = \"{}/{rest}", fixtures.display())
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join("threshold.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn an_override_folder_takes_precedence_for_its_device_family() {
    let refs = tmp("override-refs");
    let suite = threshold_suite(&refs);
    copy_dir(&root().join("reference-images"), &refs);
    let file = refs.join("box/front/256x256/msaa-1.png");
    let mut img = image::open(&file).unwrap().to_rgba8();
    for x in 10..20 {
        for y in 10..20 {
            img.put_pixel(x, y, image::Rgba([0, 255, 0, 255]));
        }
    }
    img.save(&file).unwrap();
    let out = tmp("override-run");
    let filter = "box/front/256x256/threads-1/msaa-1/pass-tiled";
    let args = [
        "run",
        suite.to_str().unwrap(),
        filter,
        "--exact",
        "--references",
        refs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    assert_eq!(vkgate(&args).status.code(), Some(1));
    let o = vkgate(&[
        "bless",
        out.to_str().unwrap(),
        "--references",
        refs.to_str().unwrap(),
        "--override",
        "test: this family draws differently",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let driver = results(&out).header.device.driver;
    let dir = refs.join("overrides").join(&driver);
    let reason = std::fs::read_to_string(dir.join("REASON.md")).unwrap();
    assert!(reason.contains("this family draws differently"), "{reason}");
    assert!(dir.join("box/front/256x256/msaa-1.png").is_file());
    let again = tmp("override-again");
    let args = [
        "run",
        suite.to_str().unwrap(),
        filter,
        "--exact",
        "--references",
        refs.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ];
    let o = vkgate(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let note = notes(&cases(&again)[0]);
    assert!(
        note.contains(&format!("reference override for {driver}")),
        "{note}"
    );
}

/// `vkgate accuracy CASE --repeat 1` into a fresh folder: its results'
/// cases and the folder.
fn accuracy_of(folder: &str, case: &str) -> (Vec<CaseResult>, PathBuf) {
    let out = tmp(folder);
    let o = vkgate(&[
        "accuracy",
        case,
        "--repeat",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (cases(&out), out)
}

/// The mean FLIP against the ground truth of the point whose name ends
/// with `suffix` (a number: JSON has no infinity or NaN).
fn flip_of(cases: &[CaseResult], suffix: &str) -> f64 {
    cases
        .iter()
        .find(|c| c.name.ends_with(suffix))
        .and_then(|c| c.metrics.get("ground_truth_flip_mean").copied())
        .filter(|f| f.is_finite())
        .unwrap_or_else(|| panic!("no {suffix}"))
}

/// For every filter at MSAA 1: the error falls as the render scale grows.
fn assert_monotone_in_scale(cases: &[CaseResult]) {
    for filter in ["nearest", "linear", "mipmapped"] {
        let e = |scale: &str| flip_of(cases, &format!("msaa-1/scale-{scale}/filter-{filter}"));
        assert!(
            e("2") < e("1") && e("1") < e("0.5"),
            "{filter}: errors at scale 0.5, 1, 2: {}, {}, {}",
            e("0.5"),
            e("1"),
            e("2")
        );
    }
}

#[test]
fn accuracy_scores_every_knob_against_the_ground_truth() {
    let (cases, out) = accuracy_of("accuracy", "box/front/256x256/threads-1/msaa-1/pass-tiled");
    // MSAA levels of the device that the suite sweeps (1 and 4 on lavapipe)
    // x 3 scales x 3 filters, and the detail levels that drop triangles.
    let knobs = cases
        .iter()
        .filter(|c| !c.name.contains("/detail-"))
        .count();
    assert!(knobs % 9 == 0 && knobs > 0, "{knobs} cases");
    // The box's 12 triangles are six UV islands of two: no simplification
    // can drop one, so no detail point repeats full detail's (the mask's
    // are tested below; simplifying is tested in the renderer).
    let detail: Vec<&str> = cases
        .iter()
        .map(|c| c.name.as_str())
        .filter(|n| n.contains("/detail-"))
        .collect();
    assert!(detail.is_empty(), "{detail:?}");
    assert!(cases.iter().all(|c| c
        .metrics
        .get("ground_truth_flip_mean")
        .is_some_and(|v| v.is_finite())));
    // The ground truth is the texture integrated over each pixel (16
    // samples, each filtered over its own footprint). Supersampling
    // approaches it: for every filter the error falls with the render scale
    // (with the old +2 LOD bias it rose from 1x to 2x). Bilinear filtering
    // beats nearest at every scale (nearest aliases).
    assert_monotone_in_scale(&cases);
    for scale in ["0.5", "1", "2"] {
        let e = |filter: &str| flip_of(&cases, &format!("msaa-1/scale-{scale}/filter-{filter}"));
        assert!(e("linear") < e("nearest"), "scale {scale}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<svg") && !html.contains("No ground-truth error measured"));
}

/// The ground truth on a real textured scan: the mask's error falls with
/// the render scale at every filter (supersampling approaches the truth;
/// with the old +2 LOD bias 1x beat 2x on the H100), and with fewer
/// triangles it rises (full, then a half, then a quarter).
#[test]
fn accuracy_ranks_the_mask_by_render_scale_and_detail() {
    let (cases, _) = accuracy_of(
        "accuracy-mask",
        "mask/front/256x256/threads-1/msaa-1/pass-tiled",
    );
    assert_monotone_in_scale(&cases);
    let d = |detail: &str| flip_of(&cases, &format!("msaa-1/scale-1/filter-mipmapped{detail}"));
    assert!(
        d("") < d("/detail-0.5") && d("/detail-0.5") < d("/detail-0.25"),
        "detail full, 0.5, 0.25: {}, {}, {}",
        d(""),
        d("/detail-0.5"),
        d("/detail-0.25")
    );
}

#[test]
fn manifest_errors_exit_2_naming_the_file_and_problem() {
    let dir = tmp("manifests");
    let bad = [
        (
            "unknown-key.toml",
            "[defaults]\nthreds = [1]\n",
            "unknown field",
        ),
        (
            "wrong-type.toml",
            "[defaults]\nthreads = \"four\"\n",
            "invalid type",
        ),
        (
            "bad-pass.toml",
            "[defaults]\npasses = [\"tiles\"]\n",
            "tiles",
        ),
        ("msaa3.toml", "[defaults]\nmsaa = [3]\n", "3"),
        ("threads0.toml", "[defaults]\nthreads = [0]\n", "0"),
        ("syntax.toml", "[defaults\n", "toml"),
    ];
    for (name, text, problem) in bad {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let o = vkgate(&["list", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(name),
            "{name}: message does not name the file: {err}"
        );
        assert!(
            err.to_lowercase().contains(&problem.to_lowercase()),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let missing = dir.join("missing-mesh.toml");
    std::fs::write(
        &missing,
        "[[fixture]]\nname = \"x\"\nmesh = \"nowhere.obj\"\ncompare = { method = \"exact\" }\n",
    )
    .unwrap();
    let o = vkgate(&[
        "run",
        missing.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nowhere.obj"));
}

/// Starts a run, waits until `n` cases are journaled, and returns the child.
fn start_and_wait(out: &Path, n: usize) -> std::process::Child {
    let child = command()
        .args(["run", "mask/", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        let lines =
            std::fs::read_to_string(out.join("results.jsonl")).map_or(0, |s| s.lines().count());
        if lines > n {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "run made no progress"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child
}

#[cfg(unix)]
#[test]
fn a_killed_run_keeps_every_finished_case_and_report_rebuilds_it() {
    let out = tmp("killed");
    let mut child = start_and_wait(&out, 4);
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    assert!(!out.join("results.json").exists());
    let o = vkgate(&["report", out.to_str().unwrap()]);
    // Cut short: never a pass, however well the finished cases did.
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let cases = cases(&out);
    assert!(cases.len() >= 4, "only {} cases survived", cases.len());
    assert!(out.join("summary.md").is_file() && out.join("report.html").is_file());
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.starts_with(&format!("# vkgate: incomplete: {} cases of ", cases.len())),
        "{summary}"
    );
}

#[cfg(unix)]
#[test]
fn sigint_stops_cleanly_after_writing_what_finished() {
    let out = tmp("interrupted");
    let mut child = start_and_wait(&out, 2);
    signal(child.id(), "INT");
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let r = results(&out);
    assert!(r.partial);
    let n = r.cases.len();
    assert!((2..112).contains(&n), "{n} cases");
}

/// A single-shot command that loses its device says so and exits 6, not
/// the usage status: the input was fine, the device was not.
#[test]
fn render_on_a_lost_device_exits_with_the_device_status() {
    let out = tmp("render-lost").join("lost.png");
    let o = vkgate(&[
        "render",
        "--suite",
        "fixtures/faults.toml",
        "fault/device-lost/front/128x128/threads-1/msaa-1/pass-tiled",
        "--out",
        out.to_str().unwrap(),
    ]);
    let said = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(vkgate_schema::exit::DEVICE_FAILED),
        "{said}"
    );
    assert!(
        said.starts_with("vkgate: device failure: device lost during "),
        "{said}"
    );
    assert!(!out.exists(), "no picture of a lost device");
}

#[cfg(unix)]
#[test]
fn render_never_replaces_a_device_node_fifo_or_symlink() {
    let dir = tmp("render-out");
    let link = dir.join("link.png");
    std::os::unix::fs::symlink(dir.join("elsewhere.png"), &link).unwrap();
    for out in [PathBuf::from("/dev/null"), link, dir.clone()] {
        let o = vkgate(&[
            "render",
            "box/front/256x256/threads-1/msaa-1/pass-tiled",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", out.display());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("not a regular file"), "{err}");
    }
    assert!(!dir.join("elsewhere.png").exists());
}

/// `bless` blesses only the picture the run recorded, from a complete run,
/// into references it may write: a tampered or symlinked picture, a partial
/// run and a run whose references lie outside this checkout are refused,
/// with nothing written.
#[test]
fn bless_verifies_what_it_blesses() {
    // Outside the checkout (the target folder is inside it).
    let refs = tmp_outside_checkout("bless-verify");
    std::fs::create_dir_all(&refs).unwrap();
    let out = tmp("bless-verify-run");
    let o = vkgate(&[
        "run",
        "re:^box/front/256x256/threads-1/msaa-1/pass-tiled$",
        "--references",
        refs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "no references yet");
    let picture = out.join("actual/box/front/256x256/msaa-1.png");
    let good = std::fs::read(&picture).unwrap();
    let bless = |extra: &[&str]| {
        let mut args = vec!["bless", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        vkgate(&args)
    };
    let refused = |o: &Output, said: &str| {
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&o.stdout)
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(said), "{err}");
        assert!(
            !refs.join("box/front/256x256/msaa-1.png").exists(),
            "nothing written"
        );
    };
    let with_refs = ["--references", refs.to_str().unwrap()];
    // The run's references (a temporary folder) are not in this checkout.
    refused(&bless(&[]), "give --references DIR");
    // A picture the run did not draw.
    let mut img = image::load_from_memory(&good).unwrap().to_rgba8();
    img.put_pixel(3, 3, image::Rgba([1, 2, 3, 255]));
    img.save(&picture).unwrap();
    refused(&bless(&with_refs), "not the picture the run recorded");
    // A symlink to the right picture.
    std::fs::remove_file(&picture).unwrap();
    let elsewhere = out.join("elsewhere.png");
    std::fs::write(&elsewhere, &good).unwrap();
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&elsewhere, &picture).unwrap();
        refused(&bless(&with_refs), "not a regular file");
        std::fs::remove_file(&picture).unwrap();
    }
    // A partial run.
    std::fs::write(&picture, &good).unwrap();
    let results = out.join("results.json");
    let text = std::fs::read_to_string(&results).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["partial"] = Value::Bool(true);
    std::fs::write(&results, v.to_string()).unwrap();
    refused(&bless(&with_refs), "incomplete run");
    // A run with injected faults.
    let mut injected = v.clone();
    injected["header"]["injected"] = serde_json::json!(["swap-rb"]);
    std::fs::write(&results, injected.to_string()).unwrap();
    refused(
        &bless(&["--references", refs.to_str().unwrap(), "--allow-partial"]),
        "ran with injected faults (swap-rb)",
    );
    // A run folder from before the BLAKE3 picture digest (FNV-1a) still
    // blesses.
    let fnv = vkgate::gate::compare::digest(&image::load_from_memory(&good).unwrap().to_rgba8());
    for c in v["cases"].as_array_mut().unwrap() {
        if c["picture_digest"].is_string() {
            c["picture_digest"] = Value::String(fnv.clone());
        }
    }
    std::fs::write(&results, v.to_string()).unwrap();
    let o = bless(&["--references", refs.to_str().unwrap(), "--allow-partial"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sidecar_path = refs.join("box/front/256x256/msaa-1.png.json");
    let sidecar = std::fs::read_to_string(&sidecar_path).unwrap();
    assert!(
        sidecar.contains("picture_digest") && sidecar.contains("vkgate_version"),
        "{sidecar}"
    );
    // A reference changed by hand is noted by the run...
    let reference = refs.join("box/front/256x256/msaa-1.png");
    let mut img = image::open(&reference).unwrap().to_rgba8();
    img.put_pixel(0, 0, image::Rgba([9, 9, 9, 255]));
    img.save(&reference).unwrap();
    let again = tmp("bless-verify-again");
    vkgate(&[
        "run",
        "re:^box/front/256x256/threads-1/msaa-1/pass-tiled$",
        "--references",
        refs.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    let c = &cases(&again)[0];
    assert!(
        notes(c).contains("is not the picture its sidecar records"),
        "{c:?}"
    );
    // ...and a sidecar that disagrees with an unchanged picture is repaired.
    std::fs::write(&picture, &good).unwrap();
    std::fs::write(&reference, &good).unwrap();
    let damaged = sidecar.replace("\"picture_digest\": \"", "\"picture_digest\": \"0");
    std::fs::write(&sidecar_path, damaged).unwrap();
    let o = bless(&["--references", refs.to_str().unwrap(), "--allow-partial"]);
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("its sidecar rewritten"), "{said}");
    let digest =
        |text: &str| serde_json::from_str::<Value>(text).unwrap()["picture_digest"].clone();
    assert_eq!(
        digest(&std::fs::read_to_string(&sidecar_path).unwrap()),
        digest(&sidecar)
    );
}

/// The mesh cache as its user meets it: a second render loads from it, a
/// corrupted entry is said, rebuilt and never trusted (the picture is the
/// same), and the rebuilt entry serves the next render.
#[test]
fn a_corrupt_mesh_cache_entry_is_rebuilt_never_trusted() {
    let dir = tmp("corrupt-cache");
    let cache = dir.join("cache");
    let render = |name: &str| {
        let out = dir.join(name);
        let o = vkgate(&[
            "--cache",
            cache.to_str().unwrap(),
            "render",
            "--mesh",
            "fixtures/cornell/cornell_box.obj",
            "--no-validation",
            "--size",
            "64x64",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            String::from_utf8_lossy(&o.stderr).into_owned(),
            std::fs::read(out).unwrap(),
        )
    };
    let (said, first) = render("first.png");
    assert!(!said.contains("from the cache"), "{said}");
    let (said, _) = render("second.png");
    assert!(said.contains("note: mesh loaded from the cache"), "{said}");
    let entries: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(entries.len(), 1, "{entries:?}");
    let mut bytes = std::fs::read(&entries[0]).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x01;
    std::fs::write(&entries[0], &bytes).unwrap();
    let (said, rebuilt) = render("rebuilt.png");
    assert!(
        said.contains("mesh cache entry not trusted")
            && said.contains("corrupt")
            && said.contains("rebuilt"),
        "{said}"
    );
    assert!(rebuilt == first, "the rebuilt load drew another picture");
    let (said, _) = render("after.png");
    assert!(said.contains("note: mesh loaded from the cache"), "{said}");
}

/// A mesh above the size limit is refused before it is read.
#[test]
fn a_mesh_above_the_size_limit_is_refused_before_reading() {
    let out = tmp("max-mesh").join("x.png");
    // Loaded once without a limit, so the mesh cache holds it: the limit
    // still refuses it (the cache serves only what loading accepts).
    let cache = tmp("max-mesh-cache");
    let cache = cache.to_str().unwrap();
    let o = vkgate(&[
        "--cache",
        cache,
        "render",
        "--mesh",
        "fixtures/cornell/cornell_box.obj",
        "--no-validation",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = vkgate(&[
        "--cache",
        cache,
        "--max-mesh-bytes",
        "1000",
        "render",
        "--mesh",
        "fixtures/cornell/cornell_box.obj",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cornell_box.obj") && err.contains("2317 bytes, above the 1000 bytes"),
        "{err}"
    );
}

/// `--max-cases` caps the expanded manifest, and a raised cap reaches the
/// workers (which load the suite too).
#[test]
fn max_cases_caps_the_manifest_and_reaches_the_workers() {
    let o = vkgate(&["--max-cases", "100", "list"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("more than 100 cases"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = tmp("max-cases");
    let o = vkgate(&[
        "--max-cases",
        "500",
        "run",
        "--exact",
        "box/front/256x256/threads-1/msaa-1/pass-tiled",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_mesh_named_outside_the_repository_is_recorded_in_the_header() {
    let outside = tmp_outside_checkout("outside");
    copy_dir(&root().join("fixtures/box"), &outside.join("box"));
    let mesh = outside.join("box/glTF/BoxTextured.gltf");
    let suite = outside.join("outside.toml");
    std::fs::write(
        &suite,
        format!(
            "[defaults]\nthreads = [1]\nmsaa = [1]\npasses = [\"tiled\"]\nresolutions = [\"64x64\"]\ncompare = {{ method = \"exact\" }}\n\
             [[fixture]]\nname = \"far\"\nmesh = \"{}\"\n[[fixture.view]]\nname = \"front\"\n\
             framed = {{ yaw = 30.0, pitch = 25.0 }}\n",
            mesh.display()
        ),
    )
    .unwrap();
    let out = tmp("outside-run");
    let o = vkgate(&[
        "run",
        suite.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    // No reference exists for it: the case fails, the header is what counts.
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        results(&out).header.meshes_outside_suite,
        [mesh.display().to_string()]
    );
    let _ = std::fs::remove_dir_all(&outside);
}

#[test]
fn merge_copies_images_refuses_other_suites_and_warns_of_missing_shards() {
    let shard = |i: u32, suite: &str, filter: &str| {
        let out = tmp(&format!("merge-shard-{i}-{}", suite.replace('/', "_")));
        let o = vkgate(&[
            "run",
            suite,
            filter,
            "--shard",
            &format!("{i}/3"),
            "--inject",
            "v-flip",
            "--no-validation",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.code().is_some_and(|c| c <= 1),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        out
    };
    let (s1, s2, s3) = (
        shard(
            1,
            "fixtures/default.toml",
            "box/front/256x256/threads-1/msaa-1",
        ),
        shard(
            2,
            "fixtures/default.toml",
            "box/front/256x256/threads-1/msaa-1",
        ),
        shard(
            3,
            "fixtures/default.toml",
            "box/front/256x256/threads-1/msaa-1",
        ),
    );
    // All three: a whole run, its failure pictures all there.
    let merged = tmp("merged-all");
    let o = vkgate(&[
        "merge",
        s1.to_str().unwrap(),
        s2.to_str().unwrap(),
        s3.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(merged.join("report.html")).unwrap();
    let imgs: Vec<&str> = html
        .split("<img src=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    assert!(!imgs.is_empty());
    for i in imgs {
        assert!(merged.join(i).is_file(), "report.html links a missing {i}");
    }
    // Two of three: merged with a warning, and incomplete.
    let partial = tmp("merged-two");
    let o = vkgate(&[
        "merge",
        s1.to_str().unwrap(),
        s3.to_str().unwrap(),
        "--out",
        partial.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("2 of 3 shards given; missing shard 2/3"),
        "{stderr}"
    );
    let summary = std::fs::read_to_string(partial.join("summary.md")).unwrap();
    assert!(summary.starts_with("# vkgate: incomplete"), "{summary}");
    // A shard of another suite is another run.
    let other = shard(2, "fixtures/faults.toml", "fault/wrong-image");
    let refused = tmp("merged-other");
    let o = vkgate(&[
        "merge",
        s1.to_str().unwrap(),
        other.to_str().unwrap(),
        "--out",
        refused.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("disagree on suite") && stderr.contains("--allow-mismatch"),
        "{stderr}"
    );
    let o = vkgate(&[
        "merge",
        s1.to_str().unwrap(),
        other.to_str().unwrap(),
        "--allow-mismatch",
        "--out",
        refused.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("merged anyway (--allow-mismatch)"));
}

#[test]
fn deqp_runner_baseline_flakes_and_skips_files_and_results_csv() {
    let dir = tmp("deqp-files");
    std::fs::create_dir_all(&dir).unwrap();
    let p = "box/front/256x256/threads-1/msaa-1/pass-";
    std::fs::write(
        dir.join("baseline.csv"),
        format!("{p}tiled,Fail\n{p}load,Fail\n"),
    )
    .unwrap();
    std::fs::write(dir.join("flakes.txt"), format!("{p}baseline\n")).unwrap();
    std::fs::write(dir.join("skips.txt"), format!("{p}(two-pass|subpass)\n")).unwrap();
    let out = dir.join("run");
    let o = vkgate(&[
        "run",
        "box/front/256x256/threads-1/msaa-1/",
        "--inject",
        "v-flip",
        "--no-validation",
        "--baseline",
        dir.join("baseline.csv").to_str().unwrap(),
        "--flakes",
        dir.join("flakes.txt").to_str().unwrap(),
        "--skips",
        dir.join("skips.txt").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    // dont-care and dynamic still fail unexpectedly.
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let status = |pass: &str| {
        csv.lines()
            .find(|l| l.starts_with(&format!("{p}{pass},")))
            .and_then(|l| l.split(',').nth(1))
            .unwrap_or_else(|| panic!("{pass} not in {csv}"))
            .to_string()
    };
    assert_eq!(status("tiled"), "ExpectedFail");
    assert_eq!(status("load"), "ExpectedFail");
    assert_eq!(status("baseline"), "KnownFlake");
    assert_eq!(status("two-pass"), "Skip");
    assert_eq!(status("subpass"), "Skip");
    assert_eq!(status("dynamic"), "Fail");
    assert_eq!(csv.lines().count(), 7);
    // A file that is not there is exit 2 naming it.
    let o = vkgate(&[
        "run",
        "box/front/256x256/threads-1/msaa-1/",
        "--baseline",
        "/nonexistent/b.csv",
        "--out",
        dir.join("run2").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/b.csv: no such file"));
}

/// A reference's sidecars replaced by FIFOs: the run (even in one process)
/// and bless end at once, never blocked opening them.
#[cfg(unix)]
#[test]
fn fifo_sidecars_never_hang_a_run_or_bless() {
    let refs = tmp("fifo-sidecars");
    copy_dir(&root().join("reference-images"), &refs);
    let dir = refs.join("box/front/256x256");
    for f in ["msaa-1.png.json", "msaa-1.envelope.json"] {
        std::fs::remove_file(dir.join(f)).unwrap();
        assert!(Command::new("mkfifo")
            .arg(dir.join(f))
            .status()
            .unwrap()
            .success());
    }
    let out = tmp("fifo-sidecars-run");
    let start = std::time::Instant::now();
    let o = vkgate(&[
        "run",
        "--exact",
        "box/front/256x256/threads-1/msaa-1/pass-tiled",
        "--no-isolation",
        "--no-validation",
        "--references",
        refs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(start.elapsed().as_secs() < 20, "the run blocked on a FIFO");
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let cases = cases(&out);
    assert!(
        cases[0].message.contains("not a regular file"),
        "{}",
        cases[0].message
    );
    let o = vkgate(&[
        "bless",
        out.to_str().unwrap(),
        "--dry-run",
        "--references",
        refs.to_str().unwrap(),
    ]);
    assert!(start.elapsed().as_secs() < 30, "bless blocked on a FIFO");
    assert!(
        o.status.code().is_some(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// From a folder that is in no repository (`/`, above every checkout), a
/// run folder cannot choose where bless writes: `--references` is needed,
/// even though the run's references lie below the current directory.
#[test]
fn bless_from_outside_any_repository_needs_references() {
    let refs = tmp("bless-outside-refs");
    copy_dir(&root().join("reference-images/box"), &refs.join("box"));
    std::fs::remove_file(refs.join("box/front/256x256/msaa-1.png")).unwrap();
    let out = tmp("bless-outside-run");
    let o = vkgate(&[
        "run",
        "--exact",
        "box/front/256x256/threads-1/msaa-1/pass-tiled",
        "--no-validation",
        "--references",
        refs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = command()
        .current_dir("/")
        .args(["bless"])
        .arg(&out)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{said}");
    assert!(
        said.contains("is in no vkgate repository") && said.contains("--references"),
        "{said}"
    );
    assert!(
        !refs.join("box/front/256x256/msaa-1.png").exists(),
        "bless wrote"
    );
}

/// Under the Apple M1 profile (MoltenVK, no samplerMipLodBias, MSAA 1, 2, 4)
/// the accuracy sweep runs, at the sample counts both sides offer, and
/// creates no sampler with a LOD bias (the command checks it).
#[test]
fn accuracy_under_a_portability_profile_uses_no_lod_bias() {
    let out = tmp("accuracy-m1");
    let o = vkgate(&[
        "accuracy",
        "box/front/256x256/threads-1/msaa-4/pass-tiled",
        "box/front/256x256/threads-1/msaa-8/pass-tiled",
        "--repeat",
        "1",
        "--profile",
        "ci/profiles/vp_gpuinfo_apple_m1_0_2_2015_osx_14_3.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names: Vec<String> = cases(&out).into_iter().map(|c| c.name).collect();
    assert!(names.iter().all(|n| n.contains("/msaa-4/")), "{names:?}");
    assert_eq!(names.len(), 9);
}

#[test]
fn references_blessed_with_other_cpu_features_say_so_on_a_cpu_device() {
    let refs = tmp("cpu-features-refs");
    copy_dir(&root().join("reference-images"), &refs);
    let sidecar = refs.join("box/front/256x256/msaa-1.png.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
    v["host_cpu_features"] = "sse4_1 sse4_2".into();
    std::fs::write(&sidecar, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    // The one case's notes, compared with `references`.
    let notes_with = |references: &Path, tag: &str| {
        let out = tmp(tag);
        let o = vkgate(&[
            "run",
            "box/front/256x256/threads-1/msaa-1/pass-tiled",
            "--exact",
            "--device",
            "lavapipe",
            "--references",
            references.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        notes(&cases(&out)[0])
    };
    let notes = notes_with(&refs, "cpu-features");
    assert!(
        notes.contains("blessed on a host whose CPU offers [sse4_1 sse4_2]; this one offers [")
            && notes.contains("lavapipe's pictures follow the host's vector instructions"),
        "{notes}"
    );
    // The committed sidecars predate the field: no note from them.
    let notes = notes_with(&root().join("reference-images"), "cpu-features-plain");
    assert!(!notes.contains("CPU offers"), "{notes}");
}

/// `vkgate bench SUITE` on lavapipe, 3 timed frames a case, into `out`,
/// with `extra` options.
fn bench_on_lavapipe(suite: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "bench",
        suite,
        "--device",
        "lavapipe",
        "--repeat",
        "3",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    vkgate(&args)
}

/// `vkgate bench` prints Table 2 from the suite's cases and, beside it, the
/// same thread counts measured interleaved in one process (where this
/// machine has the cores for more than one thread count).
#[test]
fn bench_measures_the_thread_counts_interleaved_beside_table_2() {
    let out = tmp("bench-interleaved");
    let o = bench_on_lavapipe("fixtures/bench.toml", &out, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let table = std::fs::read_to_string(out.join("table2.md")).expect("table2.md");
    assert!(
        table.contains("| threads | record ms (median) | speedup |"),
        "{table}"
    );
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let section = "## Speedup, interleaved: grid/top/512x512/threads-*/msaa-1/pass-tiled (20000 draws, 2 rounds of 5 frames per thread count)";
    if cores >= 2 {
        assert!(table.contains(section), "{table}");
        let rows: Vec<&str> = table
            .split(section)
            .nth(1)
            .unwrap_or("")
            .lines()
            .filter(|l| l.starts_with("| 1 |") || l.starts_with("| 2 |"))
            .collect();
        assert_eq!(rows.len(), 2, "{table}");
        assert!(
            rows[1].contains("× | ["),
            "a speedup with its interval: {table}"
        );
    } else {
        assert!(!table.contains("Speedup, interleaved"), "{table}");
    }
}

/// `vkgate bench --floor` measures the one-thread floor beside vkgate's
/// recorders, then the floor beside vkgate's pool at every thread count of
/// that configuration, each row with its thread time per draw.
#[test]
fn bench_floor_measures_the_floor_at_every_thread_count() {
    let out = tmp("bench-floor");
    let o = bench_on_lavapipe(
        "fixtures/bench.toml",
        &out,
        &["--floor", "--no-interleaved"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = std::fs::read_to_string(out.join("table2.md")).expect("table2.md");
    assert!(table.contains("| floor (planned calls only) |"), "{table}");
    let section = "## The cost of a draw by thread count: grid/top/512x512/threads-*/msaa-1/pass-tiled (20000 draws,";
    let rows: Vec<&str> = table
        .split(section)
        .nth(1)
        .unwrap_or_else(|| panic!("no by-thread section: {table}"))
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| threads"))
        .collect();
    let threads: Vec<&str> = rows
        .iter()
        .map(|r| r.split(" | ").next().unwrap())
        .collect();
    assert_eq!(threads, ["| 1", "| 2", "| 4", "| 8", "| 16"], "{table}");
    for r in rows {
        let cells: Vec<&str> = r.trim_matches('|').split('|').map(str::trim).collect();
        for ns in &cells[1..3] {
            assert!(ns.parse::<f64>().is_ok_and(|v| v > 0.0), "{r}");
        }
        assert!(cells[6].contains("× ["), "{r}");
    }
}

/// A case the run skipped (an MSAA level the device lacks, say) is not
/// measured interleaved either: the bench still writes Table 2, with a
/// section for each configuration that drew and none for the rest.
#[test]
fn bench_measures_interleaved_only_what_the_run_drew() {
    let dir = tmp("bench-skipped");
    let suite = dir.join("two-msaa.toml");
    std::fs::write(
        &suite,
        format!(
            r#"description = "two MSAA levels, one of which a device may lack"
[defaults]
threads = [1, 2]
msaa = [1, 2]
passes = ["tiled"]
resolutions = ["64x64"]
compare = {{ method = "threshold", channel = 3, max_failing_pixels = 256 }}
[[fixture]]
name = "box"
mesh = "{}/fixtures/box/glTF/BoxTextured.gltf"
[[fixture.view]]
name = "front"
framed = {{ yaw = 0.0, pitch = 0.0 }}
"#,
            root().display()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = bench_on_lavapipe(suite.to_str().unwrap(), &out, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let table = std::fs::read_to_string(out.join("table2.md")).expect("table2.md");
    let cases = cases(&out);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for msaa in [1, 2] {
        let drew = cases.iter().any(|c| {
            c.name == format!("box/front/64x64/threads-1/msaa-{msaa}/pass-tiled")
                && c.outcome != Outcome::Skip
        });
        let section =
            format!("## Speedup, interleaved: box/front/64x64/threads-*/msaa-{msaa}/pass-tiled");
        assert_eq!(
            table.contains(&section),
            drew && cores >= 2,
            "msaa {msaa} (drawn: {drew}): {table}\n{stderr}"
        );
    }
    assert!(!table.contains("Not measured"), "{table}");
    // This suite has no references, so its cases are regressions (exit 1);
    // a bench that stopped on the skipped configuration exited 2.
    assert_eq!(o.status.code(), Some(1), "{stderr}\n{table}");
}

/// `render --mesh` from the mesh's own folder, the name bare: a glTF whose
/// image or buffer lies outside that folder (by `..`, an absolute path, a
/// `file:` URI or a symlink) is exit 2 in every form of the mesh's path,
/// naming the resolved folder. A bare name once had the folder `""`, which
/// let `..` through and named `()`.
#[test]
fn a_mesh_named_bare_is_confined_as_its_full_path_is() {
    let dir = tmp("confine-bare");
    let m = dir.join("m");
    std::fs::create_dir_all(&m).unwrap();
    copy_dir(&root().join("fixtures/box/glTF"), &m);
    std::fs::copy(m.join("CesiumLogoFlat.png"), dir.join("secret.png")).unwrap();
    std::os::unix::fs::symlink(dir.join("secret.png"), m.join("link.png")).unwrap();
    let gltf = std::fs::read_to_string(m.join("BoxTextured.gltf")).unwrap();
    let variants = [
        (
            "i_up.gltf",
            gltf.replace("\"CesiumLogoFlat.png\"", "\"../secret.png\""),
        ),
        (
            "i_link.gltf",
            gltf.replace("\"CesiumLogoFlat.png\"", "\"link.png\""),
        ),
        (
            "b_abs.gltf",
            gltf.replace("\"BoxTextured0.bin\"", "\"/etc/passwd\""),
        ),
        (
            "b_file.gltf",
            gltf.replace("\"BoxTextured0.bin\"", "\"file:///etc/passwd\""),
        ),
        (
            "b_dotdot.gltf",
            gltf.replace("\"BoxTextured0.bin\"", "\"../../../../../../etc/passwd\""),
        ),
    ];
    let folder = m.canonicalize().unwrap();
    let cache = dir.join("cache");
    for (name, text) in &variants {
        assert_ne!(text, &gltf, "{name}: the fixture changed");
        std::fs::write(m.join(name), text).unwrap();
        for form in [
            name.to_string(),
            format!("./{name}"),
            m.join(name).display().to_string(),
        ] {
            let out = dir.join("out.png");
            let o = command()
                .current_dir(&m)
                .args(["render", "--mesh", &form, "--size", "64x64", "--out"])
                .arg(&out)
                .arg("--cache")
                .arg(&cache)
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{form}: {err}");
            assert!(
                err.contains(&format!("({})", folder.display())),
                "{form}: names the resolved folder: {err}"
            );
            assert!(!out.exists(), "{form}: drew a picture");
        }
    }
}

/// A cache entry is never served to a load that would refuse what it
/// holds: the box's texture swapped for a symlink out of its folder (same
/// size and time, so the folder's stamps do not change) is refused, not
/// served from the entry made while it lay inside.
#[test]
fn a_cache_entry_never_serves_an_asset_the_load_would_refuse() {
    let dir = tmp("confine-cache");
    let m = dir.join("m");
    std::fs::create_dir_all(&m).unwrap();
    copy_dir(&root().join("fixtures/box/glTF"), &m);
    let cache = dir.join("cache");
    let render = |form: &str| {
        command()
            .current_dir(&m)
            .args(["render", "--mesh", form, "--size", "64x64", "--out"])
            .arg(dir.join("out.png"))
            .arg("--cache")
            .arg(&cache)
            .output()
            .unwrap()
    };
    let o = render("BoxTextured.gltf");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = render(&m.join("BoxTextured.gltf").display().to_string());
    assert_eq!(o.status.code(), Some(0));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("mesh loaded from the cache"),
        "one entry for both forms: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let texture = m.join("CesiumLogoFlat.png");
    let outside = dir.join("secret.png");
    std::fs::copy(&texture, &outside).unwrap();
    let mtime = std::fs::metadata(&texture).unwrap().modified().unwrap();
    std::fs::File::options()
        .write(true)
        .open(&outside)
        .unwrap()
        .set_modified(mtime)
        .unwrap();
    std::fs::remove_file(&texture).unwrap();
    std::os::unix::fs::symlink(&outside, &texture).unwrap();
    for form in ["BoxTextured.gltf", "./BoxTextured.gltf"] {
        let o = render(form);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{form}: {err}");
        assert!(
            err.contains("symlink that leaves the mesh's folder"),
            "{form}: {err}"
        );
    }
}
