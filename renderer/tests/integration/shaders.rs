//! Shaders are fresh: the committed SPIR-V (shaders/*.spv, embedded with
//! include_bytes!) is what shaders/build.sh makes from the GLSL sources.
//!
//! Needs `glslangValidator` on PATH. Where it is missing the test prints a
//! note and passes; CI installs glslang-tools, so the check runs there. The
//! output is compared byte for byte, so the committed files must come from
//! the glslang version CI uses (the build script's flags: `-V --quiet`).

use std::path::{Path, PathBuf};
use std::process::Command;

#[test]
fn committed_spirv_matches_the_glsl_sources() {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shaders"));
    if Command::new("glslangValidator")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("note: glslangValidator not on PATH; shader freshness not checked");
        return;
    }
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("shaders-fresh");
    std::fs::create_dir_all(&out).expect("temp dir");
    let mut sources: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("shaders/")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("vert" | "frag")
            )
        })
        .collect();
    sources.sort();
    assert!(
        !sources.is_empty(),
        "no shader sources in {}",
        dir.display()
    );
    let mut stale = vec![];
    for src in &sources {
        let name = src.file_name().unwrap().to_string_lossy().into_owned();
        let fresh = out.join(format!("{name}.spv"));
        let status = Command::new("glslangValidator")
            .args(["-V", "--quiet", "-o"])
            .arg(&fresh)
            .arg(src)
            .current_dir(dir)
            .output()
            .expect("run glslangValidator");
        assert!(
            status.status.success(),
            "glslangValidator failed on {name}:\n{}{}",
            String::from_utf8_lossy(&status.stdout),
            String::from_utf8_lossy(&status.stderr)
        );
        let committed = std::fs::read(dir.join(format!("{name}.spv")));
        let fresh = std::fs::read(&fresh).expect("read compiled SPIR-V");
        match committed {
            Ok(c) if c == fresh => {}
            Ok(c) => stale.push(format!(
                "{name}.spv differs ({} bytes committed, {} compiled)",
                c.len(),
                fresh.len()
            )),
            Err(e) => stale.push(format!("{name}.spv missing: {e}")),
        }
    }
    assert!(
        stale.is_empty(),
        "stale SPIR-V; run shaders/build.sh and commit the .spv files:\n  {}",
        stale.join("\n  ")
    );
}
