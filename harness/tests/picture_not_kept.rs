//! A run whose pictures cannot be written (the worker writes each PNG
//! beside the comparison): every case says so in a note, names no missing
//! file, and keeps its digest and its verdict, with worker processes and
//! without.

mod common;

use common::{results, tmp, Env};
use vkgate_schema::{Results, Verdict};

const CASES: &str = "box/front/256x256/threads-1/msaa-1";

fn run_with_pictures_blocked(tag: &str, extra: &[&str]) -> Results {
    let out = tmp(tag);
    // An earlier run's folder (kept by --force) whose pictures/ is a file:
    // no picture can be written under it.
    std::fs::write(out.join(".vkgate-run"), "").unwrap();
    std::fs::write(out.join("pictures"), "not a folder").unwrap();
    let run = Env::QUIET_LOADER
        .command()
        .args(["run", CASES, "--jobs", "1", "--force", "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .expect("start vkgate");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    results(&out)
}

fn assert_every_picture_noted_not_kept(results: &Results) {
    let cases = &results.cases;
    assert_eq!(cases.len(), 7);
    for c in cases {
        let name = &c.name;
        assert!(
            c.notes.iter().any(|n| n.starts_with("picture not kept: ")
                && n.contains(&format!("pictures/{name}.png"))
                && n.contains("Not a directory")),
            "{name}: {:?}",
            c.notes
        );
        assert!(c.images.picture.is_none(), "{name}: {c:?}");
        assert!(c.picture_digest.is_some(), "the verdict keeps the digest");
        assert_eq!(c.verdict, Verdict::Pass, "{name}");
    }
    // Bless's copies are encoded on their own when the link has no source.
    let canonical = cases
        .iter()
        .find(|c| c.name.ends_with("pass-tiled"))
        .unwrap();
    assert_eq!(
        canonical.images.actual.as_deref(),
        Some("actual/box/front/256x256/msaa-1.png")
    );
}

#[test]
fn pictures_not_kept_are_noted_with_worker_processes() {
    assert_every_picture_noted_not_kept(&run_with_pictures_blocked("isolated", &[]));
}

#[test]
fn pictures_not_kept_are_noted_without_isolation() {
    assert_every_picture_noted_not_kept(&run_with_pictures_blocked(
        "in-process",
        &["--no-isolation"],
    ));
}
