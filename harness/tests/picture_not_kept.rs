//! A run whose pictures cannot be written (the worker writes each PNG
//! beside the comparison): every case says so in a note, names no missing
//! file, and keeps its digest and its verdict, with worker processes and
//! without.

use std::path::PathBuf;
use std::process::Command;

const CASES: &str = "box/front/256x256/threads-1/msaa-1";

fn run_with_pictures_blocked(tag: &str, extra: &[&str]) -> serde_json::Value {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("picture-not-kept-{tag}"));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    // An earlier run's folder (kept by --force) whose pictures/ is a file:
    // no picture can be written under it.
    std::fs::write(out.join(".vkgate-run"), "").unwrap();
    std::fs::write(out.join("pictures"), "not a folder").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_vkgate"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .env("XDG_RUNTIME_DIR", "/tmp")
        .args(["run", CASES, "--jobs", "1", "--force", "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .expect("start vkgate");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn assert_every_picture_noted_not_kept(results: &serde_json::Value) {
    let cases = results["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 7);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let notes: Vec<&str> = c["notes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|n| n.as_str())
            .collect();
        assert!(
            notes.iter().any(|n| n.starts_with("picture not kept: ")
                && n.contains(&format!("pictures/{name}.png"))
                && n.contains("Not a directory")),
            "{name}: {notes:?}"
        );
        assert!(c["images"].get("picture").is_none(), "{name}: {c}");
        assert!(
            c["picture_digest"].is_string(),
            "the verdict keeps the digest"
        );
        assert_eq!(c["verdict"], "pass", "{name}");
    }
    // Bless's copies are encoded on their own when the link has no source.
    let canonical = cases
        .iter()
        .find(|c| c["name"].as_str().unwrap().ends_with("pass-tiled"))
        .unwrap();
    assert_eq!(
        canonical["images"]["actual"],
        "actual/box/front/256x256/msaa-1.png"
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
