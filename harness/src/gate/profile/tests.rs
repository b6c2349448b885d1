//! The eight real profiles of ci/profiles, bad profile files, and the
//! target over a host.

use super::intersect::{paths, skip_reason};
use super::*;
use proptest::prelude::*;

fn profiles_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../ci/profiles"))
}

fn real(file: &str, name: Option<&str>) -> TargetProfile {
    load(&profiles_dir().join(file), name).unwrap()
}

fn lavapipe() -> DeviceInfo {
    let mut d = DeviceInfo::default();
    d.name = "llvmpipe".into();
    d.driver = "lavapipe".into();
    d.sample_counts = vec![1, 4];
    d.dynamic_rendering = true;
    d.timeline_semaphore = true;
    d.timestamp_valid_bits = 64;
    d
}

use vkgate_renderer::DeviceInfo;

#[test]
fn android_baseline_2022_has_no_timeline_semaphore_no_d32_depth_and_msaa_1_and_4() {
    let p = real("VP_ANDROID_baseline_2022.json", None);
    assert_eq!(p.name, "VP_ANDROID_baseline_2022");
    assert_eq!(p.api_version, "1.1.106");
    assert_eq!(p.sample_counts, [1, 4]);
    assert!(!p.timeline_semaphore && !p.d32_depth_attachment && !p.timestamps);
    assert!(!p.dynamic_rendering && p.portability_subset.is_none());
    assert_eq!(
        (p.sub_pixel_precision_bits, p.sub_texel_precision_bits),
        (4, 4)
    );
    assert_eq!(p.max_push_constants_size, 128);
    assert!(p.ignored.iter().any(|i| i == "VK_KHR_swapchain"));
    let host = lavapipe();
    assert_eq!(
        skip_reason(Some(&p), &host, 8, false, (256, 256)).unwrap(),
        "not in VP_ANDROID_baseline_2022: msaa-8 (it offers [1, 4])"
    );
    assert_eq!(skip_reason(Some(&p), &host, 4, false, (256, 256)), None);
    assert_eq!(
        skip_reason(Some(&p), &host, 1, true, (256, 256)).unwrap(),
        "not in VP_ANDROID_baseline_2022: dynamicRendering"
    );
    let taken = paths(&p).join("\n");
    assert!(taken.contains("fences and binary semaphores") && taken.contains("D16_UNORM"));
}

#[test]
fn apple_m1_lacks_sampler_mip_lod_bias_and_msaa_8_and_the_host_lacks_msaa_2() {
    let p = real("vp_gpuinfo_apple_m1_0_2_2015_osx_14_3.json", None);
    assert_eq!(p.sample_counts, [1, 2, 4]);
    let subset = p.portability_subset.clone().unwrap();
    assert!(!subset.sampler_mip_lod_bias && subset.image_view_format_swizzle);
    assert!(p.timeline_semaphore && p.d32_depth_attachment && p.timestamps);
    let host = lavapipe();
    assert!(skip_reason(Some(&p), &host, 8, false, (64, 64))
        .unwrap()
        .starts_with("not in VP_GPUINFO_Apple_M1_0_2_2015_osx_14_3: msaa-8"));
    assert!(skip_reason(Some(&p), &host, 2, false, (64, 64))
        .unwrap()
        .starts_with("host lacks: msaa-2"));
    assert!(paths(&p).join(" ").contains("without samplerMipLodBias"));
}

#[test]
fn every_shipped_profile_loads_and_the_lunarg_file_needs_a_name() {
    let mut names = vec![];
    for e in std::fs::read_dir(profiles_dir()).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "json") {
            continue;
        }
        match load(&path, None) {
            Ok(p) => names.push(p.name),
            Err(e) => {
                assert!(e.problem.contains("choose one with --profile-name"), "{e}");
                let p = load(&path, Some("VP_LUNARG_desktop_baseline_2024")).unwrap();
                assert_eq!(p.sample_counts, [1, 2, 4]);
                assert!(p.timeline_semaphore);
                names.push(p.name);
            }
        }
    }
    assert_eq!(names.len(), 8, "{names:?}");
    let rtx = real(
        "vp_gpuinfo_nvidia_geforce_rtx_4070_551_61_0_0_windows_11.json",
        None,
    );
    assert_eq!(rtx.sample_counts, [1, 2, 4, 8]);
    assert!(rtx.portability_subset.is_none());
}

#[test]
fn bad_profiles_name_the_file_and_the_problem() {
    let at = Path::new("p.json");
    let e = parse("{\n  \"a\": ,\n}", at, None).unwrap_err();
    assert_eq!(e.line, Some(2));
    assert!(e.to_string().starts_with("p.json:2: not JSON"), "{e}");
    let e = parse(
        r#"{"$schema": "https://json-schema.org/draft/2020-12/schema"}"#,
        at,
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("not a Khronos Vulkan profile"),
        "{e}"
    );
    let schema = r#""$schema": "https://schema.khronos.org/vulkan/profiles-0.8-latest.json#""#;
    let e = parse(&format!("{{{schema}, \"profiles\": {{\"A\": {{\"api-version\": \"1.3\", \"capabilities\": []}}}}}}"), at, None).unwrap_err();
    assert!(
        e.to_string()
            .contains("api-version `1.3` is not major.minor.patch"),
        "{e}"
    );
    let e = parse(&format!("{{{schema}, \"profiles\": {{\"A\": {{\"api-version\": \"1.3.0\", \"capabilities\": [\"nope\"]}}}}, \"capabilities\": {{}}}}"), at, None).unwrap_err();
    assert!(e.to_string().contains("capability block `nope`"), "{e}");
    let e = parse(&format!("{{{schema}, \"profiles\": {{\"A\": {{\"api-version\": \"1.3.0\", \"capabilities\": []}}}}}}"), at, Some("B")).unwrap_err();
    assert!(e.to_string().contains("no profile `B` (it holds A)"), "{e}");
    let ok = parse(&format!("{{{schema}, \"profiles\": {{\"A\": {{\"api-version\": \"1.3.0\", \"capabilities\": []}}}}}}"), at, None).unwrap();
    // Nothing listed: the spec minimum.
    assert_eq!(ok.sample_counts, [1, 4]);
    assert!(!ok.timeline_semaphore);
}

proptest! {
    /// Whatever JSON a file holds, loading it is a result, never a panic.
    #[test]
    fn arbitrary_json_never_panics(text in "\\PC{0,200}", schema in any::<bool>()) {
        let doc = if schema {
            format!("{{\"$schema\": \"https://schema.khronos.org/vulkan/profiles-0.8.0.json#\", \"profiles\": {text}}}")
        } else {
            text
        };
        let _ = parse(&doc, Path::new("x.json"), None);
    }

    #[test]
    fn arbitrary_json_values_never_panic(v in arb_json()) {
        let doc = serde_json::json!({
            "$schema": "https://schema.khronos.org/vulkan/profiles-0.8.0.json#",
            "profiles": {"P": {"api-version": "1.2.0", "capabilities": ["b"]}},
            "capabilities": {"b": v}
        });
        let _ = parse(&doc.to_string(), Path::new("x.json"), None);
    }
}

fn arb_json() -> impl Strategy<Value = serde_json::Value> {
    let leaf = prop_oneof![
        Just(serde_json::Value::Null),
        any::<bool>().prop_map(serde_json::Value::Bool),
        any::<i64>().prop_map(|n| serde_json::json!(n)),
        "[A-Za-z_]{0,12}".prop_map(serde_json::Value::String),
    ];
    leaf.prop_recursive(4, 32, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(serde_json::Value::Array),
            prop::collection::btree_map(
                prop_oneof![
                    Just("features".to_string()),
                    Just("properties".to_string()),
                    Just("formats".to_string()),
                    Just("extensions".to_string()),
                    Just("limits".to_string()),
                    Just("VkPhysicalDeviceProperties".to_string()),
                    Just("framebufferColorSampleCounts".to_string()),
                    "[A-Za-z]{1,8}"
                ],
                inner,
                0..4
            )
            .prop_map(|m| serde_json::Value::Object(m.into_iter().collect())),
        ]
    })
}

/// The cases of the default suite each shipped profile cannot run, whatever
/// the host: skip reasons with their counts.
#[test]
fn default_suite_skips_per_profile_snapshot() {
    let suite = crate::gate::suite::Suite::load_with(
        &PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../fixtures/default.toml"
        )),
        crate::gate::suite::LoadOptions {
            check_meshes: false,
            ..crate::gate::suite::LoadOptions::default()
        },
    )
    .unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(profiles_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let mut out = String::new();
    for f in files {
        let p = load(&f, None)
            .or_else(|_| load(&f, Some("VP_LUNARG_desktop_baseline_2024")))
            .unwrap();
        let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
        for c in suite.cases() {
            if let Some(why) = super::intersect::target_skip(
                &p,
                c.msaa,
                c.pass == vkgate_renderer::PassKind::Dynamic,
                (c.width, c.height),
            ) {
                *reasons.entry(why).or_default() += 1;
            }
        }
        out.push_str(&format!(
            "{} ({} of {} cases skipped)\n",
            p.name,
            reasons.values().sum::<usize>(),
            suite.cases().len()
        ));
        for (why, n) in reasons {
            out.push_str(&format!("  {n:>4}  {why}\n"));
        }
        for path in paths(&p) {
            out.push_str(&format!("  path  {path}\n"));
        }
    }
    insta::assert_snapshot!(out);
}
