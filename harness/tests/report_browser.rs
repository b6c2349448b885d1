//! report.html in a real browser: headless Chromium (Debian's `chromium`)
//! driven by playwright-core (ci/browser, `npm ci` there), offline, at a
//! 1280x1200 viewport. For a failing run and for a merged run of shards it
//! checks that the verdict and the first failure picture lie on the first
//! screen, that every image loaded and that no SVG element has a negative
//! size (ci/browser/check-report.mjs).
//!
//! Without the browser tools the test shows as ignored, with the reason on
//! stderr (on CI, where .ci/run installs them, it fails instead).

mod common;

use common::{root, tmp_path, Env};
use std::path::Path;
use std::process::Command;

const NAME: &str =
    "a_failing_and_a_merged_report_show_the_verdict_and_first_failure_on_the_first_screen";

fn main() {
    let args = libtest_mimic::Arguments::from_args();
    let trial = common::trial_needing(
        &args,
        NAME,
        (!tools_ready()).then(|| "chromium, node or ci/browser/node_modules missing".to_owned()),
        Some("on CI the browser test must run: chromium (setup-debian.sh), node, and `npm ci` in ci/browser"),
        a_failing_and_a_merged_report_show_the_verdict_and_first_failure_on_the_first_screen,
    );
    libtest_mimic::run(&args, vec![trial]).exit();
}

/// Whether headless Chromium, node and ci/browser's playwright-core are here.
fn tools_ready() -> bool {
    root()
        .join("ci/browser/node_modules/playwright-core")
        .is_dir()
        && Path::new("/usr/bin/chromium").exists()
        && Command::new("node").arg("--version").output().is_ok()
}

/// Runs the checker on a report (`main` checked the tools are here).
fn check(report: &Path) -> String {
    let script = root().join("ci/browser/check-report.mjs");
    let o = Command::new("node")
        .arg(script)
        .arg(report)
        .arg("--expect-failure")
        .output()
        .unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{}: {said}", report.display());
    said
}

fn a_failing_and_a_merged_report_show_the_verdict_and_first_failure_on_the_first_screen() {
    let dir = tmp_path("run");
    let filter = "box/front/256x256/threads-1/";
    let failing = dir.join("failing");
    let o = Env::QUIET_LOADER.run(&[
        "run",
        filter,
        "--inject",
        "v-flip",
        "--no-validation",
        "--out",
        failing.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let said = check(&failing.join("report.html"));
    assert!(said.contains("\"banner\": \"FAILED"), "{said}");
    let mut shards = vec![];
    for i in 1..=2 {
        let s = dir.join(format!("shard-{i}"));
        let o = Env::QUIET_LOADER.run(&[
            "run",
            filter,
            "--inject",
            "v-flip",
            "--no-validation",
            "--shard",
            &format!("{i}/2"),
            "--out",
            s.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        shards.push(s);
    }
    let merged = dir.join("merged");
    let o = Env::QUIET_LOADER.run(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let said = check(&merged.join("report.html"));
    assert!(said.contains("\"broken\": []"), "{said}");
}
