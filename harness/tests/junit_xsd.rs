//! junit.xml against Maven Surefire's test-report schema
//! (ci/junit/surefire-test-report-3.0.xsd), with `xmllint` (Debian's
//! `libxml2-utils`, which ci/setup-debian.sh installs), on a real run that
//! has passes, failures with reruns, a crash and skips.
//!
//! Surefire's schema describes one `<testsuite>` and none of `timestamp`,
//! `hostname` and `disabled`, which GitLab, Jenkins and Ant read and vkgate
//! writes: each `<testsuite>` is validated on its own with exactly those
//! three attributes removed (ci/junit/SOURCE.md).
//!
//! Without xmllint the test shows as ignored, with the reason on stderr
//! (on CI, where setup-debian.sh installs it, it fails instead).

mod common;

use common::{root, tmp_path, Env};
use std::process::Command;

const NAME: &str = "junit_xml_validates_against_surefires_schema";

fn main() {
    let args = libtest_mimic::Arguments::from_args();
    let ready = Command::new("xmllint").arg("--version").output().is_ok();
    let trial = common::trial_needing(
        &args,
        NAME,
        (!ready).then(|| "no xmllint here (apt-get install libxml2-utils)".to_owned()),
        Some("xmllint missing on CI: install libxml2-utils"),
        junit_xml_validates_against_surefires_schema,
    );
    libtest_mimic::run(&args, vec![trial]).exit();
}

fn junit_xml_validates_against_surefires_schema() {
    let dir = tmp_path("run");
    let out = dir.join("run");
    // Wrong pictures (failures, rerun once), a crash, and skips (MSAA 2).
    for (suite, filter, name) in [
        (
            "fixtures/default.toml",
            "box/front/256x256/threads-1/",
            "default",
        ),
        ("fixtures/faults.toml", "fault/crash", "faults"),
    ] {
        let o = Env::QUIET_LOADER
            .command()
            .args([
                "run",
                suite,
                filter,
                "--inject",
                "v-flip",
                "--no-validation",
            ])
            .args(["--reruns", "1", "--out"])
            .arg(out.join(name))
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let extras = regex::Regex::new(r#" (timestamp|hostname|disabled)="[^"]*""#).unwrap();
    let mut validated = 0;
    for name in ["default", "faults"] {
        let xml = std::fs::read_to_string(out.join(name).join("junit.xml")).unwrap();
        assert!(
            xml.contains("<rerunFailure") || xml.contains("<error"),
            "{xml}"
        );
        let mut rest = xml.as_str();
        while let Some(start) = rest.find("<testsuite ") {
            let end =
                rest[start..].find("</testsuite>").expect("closed") + start + "</testsuite>".len();
            let suite = extras.replace_all(&rest[start..end], "");
            let file = dir.join(format!("{name}-{validated}.xml"));
            std::fs::write(
                &file,
                format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{suite}\n"),
            )
            .unwrap();
            let o = Command::new("xmllint")
                .args(["--noout", "--schema"])
                .arg(root().join("ci/junit/surefire-test-report-3.0.xsd"))
                .arg(&file)
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{} does not validate:\n{}\n{suite}",
                file.display(),
                String::from_utf8_lossy(&o.stderr)
            );
            validated += 1;
            rest = &rest[end..];
        }
    }
    assert!(validated >= 2, "{validated} test suites validated");
}
