//! report.html in a real browser: headless Chromium (Debian's `chromium`)
//! driven by playwright-core (ci/browser, `npm ci` there), offline, at a
//! 1280x1200 viewport. For a failing run and for a merged run of shards it
//! checks that the verdict and the first failure picture lie on the first
//! screen, that every image loaded and that no SVG element has a negative
//! size (ci/browser/check-report.mjs).
//!
//! Without the browser tools the test shows as ignored, with the reason on
//! stderr (on CI, where .ci/run installs them, it fails instead).

use std::path::{Path, PathBuf};
use std::process::Command;

const NAME: &str =
    "a_failing_and_a_merged_report_show_the_verdict_and_first_failure_on_the_first_screen";

fn main() {
    let args = libtest_mimic::Arguments::from_args();
    let trial = match (tools_ready(), std::env::var_os("CI").is_some()) {
        (true, _) => libtest_mimic::Trial::test(NAME, || {
            a_failing_and_a_merged_report_show_the_verdict_and_first_failure_on_the_first_screen();
            Ok(())
        }),
        (false, true) => libtest_mimic::Trial::test(NAME, || {
            Err("on CI the browser test must run: chromium (setup-debian.sh), node, and `npm ci` in ci/browser".into())
        }),
        (false, false) => {
            if !args.list {
                eprintln!("report_browser: {NAME} ignored: chromium, node or ci/browser/node_modules missing");
            }
            libtest_mimic::Trial::test(NAME, || Ok(())).with_ignored_flag(true)
        }
    };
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

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn vkgate(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vkgate"))
        .current_dir(root())
        .env("XDG_RUNTIME_DIR", "/tmp")
        .args(args)
        .output()
        .unwrap()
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
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report-browser");
    let _ = std::fs::remove_dir_all(&dir);
    let filter = "box/front/256x256/threads-1/";
    let failing = dir.join("failing");
    let o = vkgate(&[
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
        let o = vkgate(&[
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
    let o = vkgate(&[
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
