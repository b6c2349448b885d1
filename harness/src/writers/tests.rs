//! Tests of the writers: snapshots of summary.md, junit.xml and
//! failures.csv, and of a run folder's files written whole.

use super::run_folder::write_all;
use super::{failures, junit, summary, WriteOptions};
use crate::results::tests::{sample, TempDir};
use std::fs;
use vkgate_schema::*;

fn opts(flaky_is_failure: bool) -> WriteOptions {
    WriteOptions {
        flaky_is_failure,
        ..WriteOptions::default()
    }
}

#[test]
fn summary_snapshot() {
    insta::assert_snapshot!("summary", summary::render(&sample(), &opts(false)));
}

#[test]
fn summary_without_expectations_snapshot() {
    let mut r = sample();
    r.cases.truncate(2);
    r.header.expectations = ExpectationsInfo {
        device_folder: Some("ci/expectations/turnip".into()),
        found: false,
    };
    r.header.validation = ValidationInfo::default();
    r.header.shard = Some((2, 4));
    r.partial = true;
    r.wall_ms = 0.0;
    insta::assert_snapshot!("summary_no_expectations", summary::render(&r, &opts(true)));
}

#[test]
fn junit_snapshot() {
    let xml = junit::render(&sample(), &opts(false)).unwrap();
    insta::assert_snapshot!("junit", xml);
}

#[test]
fn junit_flakes_fail_when_asked() {
    let xml = junit::render(&sample(), &opts(true)).unwrap();
    assert!(xml.contains(r#"type="flake""#), "{xml}");
    assert!(xml.contains("rerunError") || xml.contains("rerunFailure"));
}

#[test]
fn junit_one_suite_per_run() {
    let options = WriteOptions {
        junit_grouping: junit::Grouping::PerRun,
        ..WriteOptions::default()
    };
    let xml = junit::render(&sample(), &options).unwrap();
    assert_eq!(xml.matches("<testsuite ").count(), 1, "{xml}");
    assert!(xml.contains(r#"name="fixtures/default.toml""#));
}

#[test]
fn failures_snapshot() {
    insta::assert_snapshot!("failures", failures::render(&sample()));
}

#[test]
fn failures_csv_reads_as_case_outcome_lines() {
    let csv = failures::render(&sample());
    for line in csv.lines().filter(|l| !l.starts_with('#')) {
        let (name, outcome) = line.split_once(',').unwrap();
        assert!(name.contains('/'));
        assert!(outcome.parse::<Outcome>().unwrap().is_failure());
    }
    assert!(!csv
        .lines()
        .any(|l| l.starts_with("cube/front/256x256/threads-2")));
}

#[test]
fn write_all_leaves_no_temp_file() {
    let dir = TempDir::new("atomic");
    write_all(dir.path(), &sample()).unwrap();
    // A second write replaces the first.
    write_all(dir.path(), &sample()).unwrap();
    let mut names: Vec<String> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "failures.csv",
            "junit.xml",
            "results.csv",
            "results.json",
            "summary.md"
        ]
    );
}
