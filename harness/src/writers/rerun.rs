//! The command that reruns one case as the run ran it: same suite, device,
//! references, validation and injected faults. Printed in report.html's
//! failure groups, in junit.xml's failure bodies and at the end of a run,
//! so it must work as printed.

use crate::shell::quote;
use std::path::Path;
use vkgate_schema::RunHeader;

/// `vkgate run SUITE --exact CASE --device D [--references R]
/// [--no-validation] [--inject K]… --out rerun-DIR`.
pub fn rerun_command(header: &RunHeader, case: &str) -> String {
    let mut words = vec!["vkgate".to_string(), "run".into()];
    if !header.suite.is_empty() {
        words.push(quote(&header.suite));
    }
    words.extend(["--exact".into(), quote(case)]);
    if !header.device.driver.is_empty() {
        words.extend(["--device".into(), quote(&header.device.driver)]);
    }
    if let Some(r) = header.references.as_deref() {
        if !is_default_references(&header.suite, r) {
            words.extend(["--references".into(), quote(r)]);
        }
    }
    if !header.validation.enabled {
        words.push("--no-validation".into());
    }
    for k in &header.injected {
        words.extend(["--inject".into(), quote(k)]);
    }
    words.extend(["--out".into(), "rerun".into()]);
    words.join(" ")
}

/// Whether `references` is the suite's own `reference-images/`, which `run`
/// finds without being told.
fn is_default_references(suite: &str, references: &str) -> bool {
    let root = crate::gate::suite::root_of(Path::new(suite));
    let default = std::path::absolute(root.join("reference-images")).unwrap_or_default();
    std::path::absolute(references).is_ok_and(|r| r == default)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_device_references_validation_and_faults_and_quotes_what_needs_it() {
        let mut h = RunHeader::new();
        h.suite = "fixtures/default.toml".into();
        h.device.driver = "lavapipe".into();
        h.validation.enabled = true;
        h.references = Some("/tmp/my refs".into());
        h.injected = vec!["slow-gpu=25%".into()];
        assert_eq!(
            rerun_command(&h, "box/front/256x256/threads-1/msaa-4/pass-tiled"),
            "vkgate run fixtures/default.toml --exact box/front/256x256/threads-1/msaa-4/pass-tiled \
             --device lavapipe --references '/tmp/my refs' --inject slow-gpu=25% --out rerun"
        );
        h.validation.enabled = false;
        h.references = None;
        h.injected.clear();
        assert!(rerun_command(&h, "a/b").ends_with("--device lavapipe --no-validation --out rerun"));
    }

    #[test]
    fn the_suites_own_references_are_left_out() {
        let mut h = RunHeader::new();
        h.suite = "fixtures/default.toml".into();
        h.validation.enabled = true;
        let root = crate::gate::suite::root_of(Path::new(&h.suite));
        h.references = Some(root.join("reference-images").display().to_string());
        assert!(!rerun_command(&h, "x").contains("--references"));
        assert_eq!(quote("it's"), "'it'\\''s'");
    }
}
