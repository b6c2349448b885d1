//! The envelope comparison end to end: every injected fault that can change
//! a picture is caught and the undisturbed run passes, on lavapipe and, where
//! installed, on SwiftShader (a second implementation, judged against the
//! lavapipe envelopes); a missing, broken or stale envelope fails its case
//! naming the file, never passes silently.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SWIFTSHADER_ICD: &str = "/usr/lib/chromium/vk_swiftshader_icd.json";

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("envelope-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn vkgate(args: &[&str], icd: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vkgate"));
    c.current_dir(root()).args(args);
    if let Some(icd) = icd {
        c.env("VK_DRIVER_FILES", icd);
    }
    c.output().expect("run vkgate")
}

fn cases(dir: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(dir.join("results.json")).expect("results.json");
    let v: Value = serde_json::from_str(&text).unwrap();
    v["cases"].as_array().cloned().unwrap_or_default()
}

/// One case per fixture and MSAA level the device has, tiled, one thread;
/// `drop-secondary` needs two threads and a mesh of many draws.
const FILTER: &str =
    "re:^(mask|box|box-glb|cornell)/front/256x256/threads-1/msaa-[14]/pass-(tiled|two-pass)$";

/// Every picture fault of the catalogue, with the cases it cannot change
/// (parts of their names; README, "Injected faults"): the Cornell box has
/// no texture, the textured meshes one material, and one sample has
/// nothing to resolve.
const FAULTS: [(&str, &[&str]); 16] = [
    ("viewport-shift=1px", &[]),
    ("viewport-shift=0.5px", &[]),
    ("lod-bias=2", &["cornell/"]),
    ("nearest", &["cornell/"]),
    ("v-flip", &["cornell/"]),
    ("drop-draw", &[]),
    ("clear-off=8", &[]),
    ("block", &[]),
    ("swap-rb", &[]),
    ("resolve-one-sample", &["/msaa-1/"]),
    ("depth-off", &[]),
    ("depth-reversed", &[]),
    ("cull-wrong-face", &[]),
    ("srgb-skip", &[]),
    ("srgb-double", &[]),
    ("material-swap", &["mask/", "box/", "box-glb/"]),
];

fn devices() -> Vec<(&'static str, Option<&'static str>)> {
    let mut d = vec![("lavapipe", None)];
    if Path::new(SWIFTSHADER_ICD).is_file() {
        d.push(("swiftshader", Some(SWIFTSHADER_ICD)));
    } else {
        eprintln!("envelope: SwiftShader not installed ({SWIFTSHADER_ICD}); lavapipe only");
    }
    d
}

#[test]
fn every_visible_fault_is_caught_and_a_plain_run_passes_on_every_implementation() {
    for (device, icd) in devices() {
        let out = tmp(&format!("{device}-plain"));
        let o = vkgate(&["run", FILTER, "--out", out.to_str().unwrap()], icd);
        let ran: Vec<Value> = cases(&out)
            .into_iter()
            .filter(|c| c["outcome"] != "skip")
            .collect();
        assert!(ran.len() >= 16, "{device}: {} cases ran", ran.len());
        for c in &ran {
            // A defect of the device listed in its fails.csv (with the
            // evidence) is an expected failure; anything else must pass.
            assert!(
                c["outcome"] == "pass" || c["verdict"] == "expected-fail",
                "{device}: legal variation failed: {c}"
            );
        }
        assert_eq!(o.status.code(), Some(0), "{device}");
        for (fault, invisible_in) in FAULTS {
            let out = tmp(&format!("{device}-{fault}"));
            vkgate(
                &[
                    "run",
                    FILTER,
                    "--reruns",
                    "0",
                    "--inject",
                    fault,
                    "--out",
                    out.to_str().unwrap(),
                ],
                icd,
            );
            for c in cases(&out).iter().filter(|c| c["outcome"] != "skip") {
                let name = c["name"].as_str().unwrap();
                if invisible_in.iter().any(|part| name.contains(part)) {
                    continue;
                }
                assert_eq!(
                    c["outcome"], "fail",
                    "{device}: {fault} went undetected in {}",
                    c["name"]
                );
            }
        }
    }
}

#[test]
fn a_dropped_secondary_is_caught_where_it_can_change_the_picture() {
    let out = tmp("drop-secondary");
    vkgate(
        &[
            "run",
            "re:^mask/front/256x256/threads-[12]/msaa-1/pass-tiled$",
            "--no-validation",
            "--reruns",
            "0",
            "--inject",
            "drop-secondary",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    let c = cases(&out);
    let outcome = |t: u32| {
        c.iter()
            .find(|c| c["key"]["threads"] == t)
            .map(|c| c["outcome"].as_str().unwrap().to_string())
    };
    // One thread has nothing to drop; two threads miss half the mask.
    assert_eq!(outcome(1).as_deref(), Some("pass"));
    assert_eq!(outcome(2).as_deref(), Some("fail"));
}

/// What is broken, how, and what the failure must say.
type Breakage = (&'static str, fn(&Path), &'static str);

#[test]
fn a_missing_broken_or_stale_envelope_fails_naming_the_file() {
    let case = "box/front/256x256/threads-1/msaa-1/pass-tiled";
    let dir = "box/front/256x256";
    let breakages: [Breakage; 6] = [
        (
            "widened",
            // All-0 and all-255 bounds with a sidecar rewritten to match,
            // as a pull request touching only these files could: every
            // fault would pass them.
            |d| {
                let lo = image::RgbaImage::from_pixel(256, 256, image::Rgba([0; 4]));
                let hi = image::RgbaImage::from_pixel(256, 256, image::Rgba([255; 4]));
                rewrite_bounds(d, &lo, &hi);
            },
            "width: 100.00 % of the pixels",
        ),
        (
            "uncontained",
            // One channel of one pixel below the reference's own value.
            |d| {
                let lo = vkgate::gate::compare::load_png(&d.join("msaa-1.lo.png")).unwrap();
                let mut hi = vkgate::gate::compare::load_png(&d.join("msaa-1.hi.png")).unwrap();
                let r = vkgate::gate::compare::load_png(&d.join("msaa-1.png")).unwrap();
                let mut p = r.get_pixel(128, 128).0;
                p[0] = p[0].saturating_sub(1);
                *hi.get_pixel_mut(128, 128) = image::Rgba(p);
                let mut lo = lo;
                let l = lo.get_pixel_mut(128, 128);
                l.0[0] = l.0[0].min(p[0]);
                rewrite_bounds(d, &lo, &hi);
            },
            "containment: 1 pixels of the reference lie outside the bounds, the first at (128, 128)",
        ),
        (
            "edited",
            // A bound changed without its sidecar.
            |d| {
                let mut lo = vkgate::gate::compare::load_png(&d.join("msaa-1.lo.png")).unwrap();
                let l = lo.get_pixel_mut(3, 3);
                l.0[1] = if l.0[1] == 0 { 1 } else { l.0[1] - 1 };
                vkgate::gate::compare::save_png(&d.join("msaa-1.lo.png"), &lo).unwrap();
            },
            "msaa-1.lo.png: its pixels are not those",
        ),
        (
            "missing",
            |d| std::fs::remove_file(d.join("msaa-1.lo.png")).unwrap(),
            "no envelope",
        ),
        (
            "broken",
            |d| std::fs::write(d.join("msaa-1.hi.png"), b"\x89PNG not really").unwrap(),
            "bad envelope",
        ),
        (
            "stale",
            |d| {
                let f = d.join("msaa-1.envelope.json");
                let t = std::fs::read_to_string(&f).unwrap();
                let t = t.replace("\"reference_digest\": \"", "\"reference_digest\": \"0");
                std::fs::write(f, t).unwrap();
            },
            "stale envelope",
        ),
    ];
    for (what, breakage, said) in breakages {
        let refs = tmp(&format!("refs-{what}"));
        copy_dir(&root().join("reference-images").join(dir), &refs.join(dir));
        breakage(&refs.join(dir));
        let out = tmp(&format!("run-{what}"));
        let o = vkgate(
            &[
                "run",
                "--exact",
                case,
                "--references",
                refs.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            None,
        );
        assert_eq!(o.status.code(), Some(1), "{what}");
        let c = &cases(&out)[0];
        let message = c["message"].as_str().unwrap();
        assert_eq!(c["outcome"], "fail", "{what}: {c}");
        assert!(message.contains(said), "{what}: {message}");
        assert!(
            message.contains(&refs.join(dir).display().to_string()),
            "{what}: {message}"
        );
    }
}

/// Writes `lo` and `hi` beside `d/msaa-1.png` and records their digests
/// in its sidecar, as `vkgate envelope` would.
fn rewrite_bounds(d: &Path, lo: &image::RgbaImage, hi: &image::RgbaImage) {
    vkgate::gate::compare::save_png(&d.join("msaa-1.lo.png"), lo).unwrap();
    vkgate::gate::compare::save_png(&d.join("msaa-1.hi.png"), hi).unwrap();
    let sidecar = d.join("msaa-1.envelope.json");
    let mut meta: Value =
        serde_json::from_str(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
    meta["lo_digest"] = vkgate::gate::compare::picture_digest(lo).into();
    meta["hi_digest"] = vkgate::gate::compare::picture_digest(hi).into();
    std::fs::write(sidecar, meta.to_string()).unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// The rule that derives MSAA levels the blessing device lacks, checked
/// where it can be: derive MSAA 4 from MSAA 1 alone (leaving the real MSAA 4
/// references out), then judge real MSAA 4 pictures of lavapipe and
/// SwiftShader with it. They must pass; a fault must still fail.
#[test]
fn a_derived_level_passes_real_pictures_and_catches_a_fault() {
    let refs = tmp("derived-refs");
    let dirs = [
        "box/front/256x256",
        "cornell/front/256x256",
        "mask/front/256x256",
    ];
    for dir in dirs {
        copy_dir(&root().join("reference-images").join(dir), &refs.join(dir));
    }
    let o = vkgate(
        &[
            "envelope",
            "re:^(box|cornell|mask)/",
            "--derive",
            "4",
            "--from",
            "1",
            "--references",
            refs.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for dir in dirs {
        for f in ["msaa-4.png", "msaa-4-post.png"] {
            std::fs::remove_file(refs.join(dir).join(f)).unwrap();
        }
    }
    let filter = "re:^(box|cornell|mask)/front/256x256/threads-1/msaa-4/";
    for (device, icd) in devices() {
        // A resolve that returns one sample leaves silhouettes inside their
        // hull: only the share of blended silhouette pixels catches it on
        // the boxes, and only the share of edge pixels left at the clear
        // colour on the mask (whose silhouette pixels are mostly seams
        // between draws of one textured surface).
        for inject in [
            None,
            Some("viewport-shift=0.5px"),
            Some("resolve-one-sample"),
        ] {
            let out = tmp(&format!("derived-{device}-{}", inject.unwrap_or("plain")));
            let mut args = vec![
                "run",
                filter,
                "--references",
                refs.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ];
            if let Some(i) = inject {
                args.extend(["--inject", i, "--reruns", "0"]);
            }
            vkgate(&args, icd);
            let c = cases(&out);
            assert_eq!(c.len(), 21, "{device}");
            let want = if inject.is_some() { "fail" } else { "pass" };
            for c in &c {
                if c["verdict"] == "expected-fail" && inject.is_none() {
                    continue; // SwiftShader's listed Cornell box defect
                }
                assert_eq!(c["outcome"], want, "{device} {inject:?}: {c}");
                assert!(c["notes"].to_string().contains("derived envelope"), "{c}");
                let clear_edges = c["metrics"]["envelope_clear_edge_fraction"].as_f64();
                assert!(clear_edges.is_some(), "{c}");
                if inject.is_none() {
                    assert!(clear_edges < Some(0.05), "{device}: {c}");
                }
                let mask = c["name"].as_str().unwrap().starts_with("mask/");
                if mask && inject == Some("resolve-one-sample") {
                    assert!(
                        c["message"]
                            .as_str()
                            .unwrap()
                            .contains("show only the clear colour"),
                        "{device}: {c}"
                    );
                }
            }
        }
    }
}

/// `vkgate calibrate` on the default suite, on every implementation here:
/// held-out legal variations must pass the suite's envelope and every
/// visible fault must fail it (exit 0), with a record per picture and method.
#[test]
fn calibrate_finds_no_defect_on_any_implementation() {
    for (device, icd) in devices() {
        let out = tmp(&format!("calibrate-{device}"));
        let o = vkgate(&["calibrate", "--out", out.to_str().unwrap()], icd);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{device}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let text = std::fs::read_to_string(out.join("calibration.json")).unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        let records = v["records"].as_array().unwrap();
        assert!(records.len() >= 16 * 18 * 5, "{device}: {}", records.len());
        for r in records {
            assert!(
                r["margin"].is_null() || r["margin"].as_f64().unwrap() >= 0.0,
                "{r}"
            );
        }
        let md = std::fs::read_to_string(out.join("calibration.md")).unwrap();
        // Held-out variations are legal on the blessing device only; the
        // cases of a device's fails.csv are not legal pictures.
        let legal = if device == "lavapipe" { 80 } else { 14 };
        assert!(out.join("calibration.html").is_file());
        assert!(
            md.contains(&format!("| envelope | {legal} | 0 |")),
            "{device}: {md}"
        );
    }
}

#[test]
fn bad_calibration_input_is_a_usage_error() {
    let o = vkgate(&["calibrate", "nosuchcase"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no case matches nosuchcase"));
}

/// `report NEW BASE` names an envelope that changed between the runs (its
/// lower bound lowered at one pixel, the sidecar updated to match, as a
/// pull request could), beside the outcome diff, in its output and in
/// summary.md.
#[test]
fn report_against_a_base_names_a_changed_envelope() {
    let case = "box/front/256x256/threads-1/msaa-1/pass-tiled";
    let dir = "box/front/256x256";
    let refs = tmp("changed-refs");
    copy_dir(&root().join("reference-images").join(dir), &refs.join(dir));
    let run = |name: &str| {
        let out = tmp(name);
        let o = vkgate(
            &[
                "run",
                "--exact",
                case,
                "--no-validation",
                "--references",
                refs.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            None,
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        out
    };
    let base = run("changed-base");
    let d = refs.join(dir);
    let mut lo = vkgate::gate::compare::load_png(&d.join("msaa-1.lo.png")).unwrap();
    let hi = vkgate::gate::compare::load_png(&d.join("msaa-1.hi.png")).unwrap();
    let l = lo.get_pixel_mut(0, 0);
    l.0[0] = l.0[0].saturating_sub(4);
    rewrite_bounds(&d, &lo, &hi);
    let new = run("changed-new");
    let o = vkgate(
        &["report", new.to_str().unwrap(), base.to_str().unwrap()],
        None,
    );
    let said = String::from_utf8_lossy(&o.stdout);
    let line = "the envelope (lower bound) of box/front/256x256 msaa-1 changed";
    assert!(said.contains(line), "{said}");
    assert!(
        said.contains("the envelope's sidecar of box/front/256x256 msaa-1 changed"),
        "{said}"
    );
    assert!(
        !said.contains("the reference of"),
        "the reference did not change: {said}"
    );
    let summary = std::fs::read_to_string(new.join("summary.md")).unwrap();
    assert!(summary.contains(line), "{summary}");
    let html = std::fs::read_to_string(new.join("report.html")).unwrap();
    assert!(html.contains(line), "report.html");
}
