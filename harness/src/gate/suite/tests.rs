use super::*;
use proptest::prelude::*;
use std::path::PathBuf;

fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/suite")
        .join(rel)
}

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel)
}

fn small() -> Suite {
    match Suite::load(&data("small.toml")) {
        Ok(s) => s,
        Err(e) => panic!("small.toml should load: {e}"),
    }
}

fn names(cases: &[&Case]) -> Vec<String> {
    cases.iter().map(|c| c.name.clone()).collect()
}

#[test]
fn expansion_order_and_names() {
    let suite = small();
    let names: Vec<&str> = suite.cases().iter().map(|c| c.name.as_str()).collect();
    insta::assert_snapshot!(names.join("\n"));
}

#[test]
fn case_fields_and_sharing() {
    let suite = small();
    let c = suite
        .case("tri/side/64x48/threads-2/msaa-4/pass-two-pass")
        .expect("case exists");
    assert_eq!((c.width, c.height, c.threads, c.msaa), (64, 48, 2, 4));
    assert_eq!(c.pass, PassKind::TwoPass);
    assert_eq!(c.timeout, Duration::from_secs(5));
    assert_eq!(*c.compare, Method::Exact);
    assert!(matches!(c.view.camera, Camera::LookAt { fov, .. } if fov == 60.0));
    let FixtureSource::Mesh(mesh) = &c.fixture.source else {
        panic!("tri is a mesh fixture")
    };
    assert!(mesh.is_absolute() && mesh.ends_with("meshes/tiny.obj"));
    // Cases of one fixture share it rather than copy it.
    let other = suite
        .case("tri/front/32x32/threads-1/msaa-1/pass-tiled")
        .unwrap();
    assert!(Arc::ptr_eq(&c.fixture, &other.fixture));
    assert!(Arc::ptr_eq(&c.compare, &other.compare));
}

#[test]
fn fault_and_grid_fixtures() {
    let suite = small();
    let crash = suite
        .case("fault/crash/front/64x64/threads-1/msaa-1/pass-tiled")
        .expect("fault fixture gets its default name and view");
    assert_eq!(crash.fixture.source.fault(), Some(FaultKind::Crash));
    assert_eq!(crash.timeout, Duration::from_secs(1));
    let grid = suite
        .fixtures
        .iter()
        .find(|f| f.name == "grid")
        .expect("grid fixture");
    let FixtureSource::Grid(g) = &grid.source else {
        panic!("grid is a grid fixture")
    };
    assert_eq!((g.instances(), g.draws()), (200, 400));
    assert_eq!(g.spacing, 1.25);
}

#[test]
fn bounds_are_parsed() {
    let suite = small();
    assert_eq!(suite.bounds.len(), 2);
    let b = &suite.bounds[0];
    assert_eq!(b.metric, Metric::Record);
    assert_eq!(b.min_cores, Some(4));
    assert!(matches!(&b.limit, Limit::Ratio { at_most, .. } if *at_most == 0.5));
    let c = suite
        .case("grid/front/64x64/threads-4/msaa-1/pass-tiled")
        .unwrap();
    assert!(b.case.matches(c));
    assert_eq!(
        b.baseline_for(c).as_deref(),
        Some("grid/front/64x64/threads-1/msaa-1/pass-tiled")
    );
    let b = &suite.bounds[1];
    assert_eq!(b.limit, Limit::Absolute(Duration::from_millis(20)));
    assert_eq!(b.device_class, vec![DeviceClass::Discrete]);
    assert_eq!(b.baseline_for(c), None);
}

#[test]
fn reference_paths_and_canonical_cases() {
    let suite = small();
    let plain = suite
        .case("tri/front/32x32/threads-2/msaa-4/pass-tiled")
        .unwrap();
    assert_eq!(
        plain.reference_path(),
        PathBuf::from("tri/front/32x32/msaa-4.png")
    );
    assert!(!plain.is_canonical());
    let post = suite
        .case("tri/front/32x32/threads-1/msaa-4/pass-two-pass")
        .unwrap();
    assert_eq!(
        post.reference_path(),
        PathBuf::from("tri/front/32x32/msaa-4-post.png")
    );
    assert!(post.is_canonical());
    let fault = suite
        .case("fault/crash/front/64x64/threads-1/msaa-1/pass-tiled")
        .unwrap();
    assert_eq!(
        fault.reference_path(),
        PathBuf::from("fault/crash/front/64x64/msaa-1.png")
    );
    // Exactly one canonical case per reference file.
    let mut per_file: HashMap<PathBuf, usize> = HashMap::new();
    for c in suite.cases() {
        *per_file.entry(c.reference_path()).or_default() += usize::from(c.is_canonical());
    }
    assert!(per_file.values().all(|&n| n == 1), "{per_file:?}");
}

/// Every broken manifest names its file, the line (where there is one) and
/// the problem.
#[test]
fn manifest_errors_name_file_line_and_problem() {
    let table: &[(&str, Option<usize>, &str)] = &[
        ("unknown-key.toml", Some(7), "unknown field `colour`"),
        ("wrong-type.toml", Some(7), "invalid type: string \"four\""),
        (
            "unknown-pass.toml",
            Some(7),
            "unknown pass configuration `tiles`",
        ),
        (
            "msaa-3.toml",
            Some(7),
            "MSAA sample count must be 1, 2, 4 or 8, got 3",
        ),
        (
            "threads-0.toml",
            Some(7),
            "thread count must be between 1 and 64, got 0",
        ),
        (
            "missing-mesh.toml",
            Some(6),
            "mesh file `../meshes/absent.gltf` does not exist",
        ),
        ("duplicate-case.toml", Some(7), "`threads` lists `2` twice"),
        (
            "duplicate-fixture.toml",
            Some(9),
            "duplicate fixture name `tri` (first defined on line 4)",
        ),
        (
            "duplicate-view.toml",
            Some(11),
            "duplicate view name `front` in fixture `tri` (first defined on line 8)",
        ),
        ("syntax.toml", Some(6), "invalid basic string"),
        (
            "empty-axis.toml",
            Some(7),
            "`msaa` must list at least one value",
        ),
        ("bad-resolution.toml", Some(7), "invalid resolution `512x0`"),
        (
            "no-compare.toml",
            Some(1),
            "fixture `tri` has no comparison method",
        ),
        (
            "fault-name.toml",
            Some(5),
            "invalid fixture name `fault/crashy`",
        ),
        ("bound-no-of.toml", Some(10), "a ratio `at_most` needs `of"),
        (
            "no-camera.toml",
            Some(7),
            "view `front` needs exactly one camera",
        ),
        ("bad-timeout.toml", Some(7), "invalid duration `soon`"),
        ("bad-name.toml", Some(5), "invalid fixture name `tri/`"),
        ("no-source.toml", Some(4), "fixture `tri` draws nothing"),
        ("bound-no-case.toml", Some(8), "`case` matches no case"),
        ("no-fixtures.toml", None, "the suite has no fixtures"),
        ("mesh-format.toml", Some(6), "unsupported format"),
    ];
    let mut wrong = Vec::new();
    for &(file, line, problem) in table {
        let path = data("bad").join(file);
        let err = match Suite::load(&path) {
            Ok(_) => {
                wrong.push(format!("{file}: loaded"));
                continue;
            }
            Err(e) => e,
        };
        let shown = err.to_string();
        let prefix = match line {
            Some(l) => format!("{}:{l}:", path.display()),
            None => format!("{}: ", path.display()),
        };
        if err.line != line || !shown.starts_with(&prefix) || !shown.contains(problem) {
            wrong.push(format!("{file}: got `{shown}` (line {:?})", err.line));
        }
    }
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}

#[test]
fn unreadable_manifest_names_file() {
    let err = Suite::load(&data("absent.toml")).unwrap_err();
    let shown = err.to_string();
    assert!(
        shown.contains("absent.toml") && shown.contains("cannot read"),
        "{shown}"
    );
}

#[test]
fn errors_point_at_columns() {
    // toml reports a bad array element at the array's opening bracket.
    let src = "[defaults]\nmsaa = [1, 3]\n";
    let err = Suite::parse(src, Path::new("x.toml"), LoadOptions::default()).unwrap_err();
    assert_eq!((err.line, err.column), (Some(2), Some(8)), "{err}");
}

#[test]
fn passes_all_expands_in_spec_order() {
    let src = r#"
        [defaults]
        passes = "all"
        compare = { method = "exact" }
        [[fixture]]
        name = "t"
        mesh = "meshes/tiny.obj"
    "#;
    let suite = Suite::parse(src, &data("inline.toml"), LoadOptions::default()).unwrap();
    let passes: Vec<PassKind> = suite.cases().iter().map(|c| c.pass).collect();
    assert_eq!(passes, PassKind::ALL.to_vec());
    let err = Suite::parse(
        &src.replace("\"all\"", "\"most\""),
        &data("inline.toml"),
        LoadOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("\"all\""), "{err}");
}

#[test]
fn resolution_parsing() {
    assert_eq!(
        "640x480".parse::<Resolution>(),
        Ok(Resolution {
            width: 640,
            height: 480
        })
    );
    for bad in [
        "640", "x480", "640x", "0x1", "1x8193", "+5x5", "5 x5", "axb", "",
    ] {
        assert!(bad.parse::<Resolution>().is_err(), "{bad}");
    }
}

#[test]
fn filters_behave_like_libtest() {
    let suite = small();
    let sel = |f: &[&str], s: &[&str], exact| {
        let filter = Filter::new(f, s, exact).unwrap();
        names(&suite.select(&filter, None))
    };
    let all = sel(&[], &[], false);
    assert_eq!(all.len(), suite.cases().len());
    // Substrings, any of them.
    let some = sel(&["msaa-4/pass-two", "fault/"], &[], false);
    assert!(some
        .iter()
        .all(|n| n.contains("msaa-4/pass-two") || n.starts_with("fault/")));
    assert_eq!(some.len(), 2 * 2 * 2 + 1);
    // Skips subtract.
    let skipped = sel(&[], &["fault/", "grid"], false);
    assert_eq!(skipped.len(), 2 * 2 * 2 * 2 * 2);
    // Exact is whole names only.
    let name = "tri/front/32x32/threads-1/msaa-1/pass-tiled";
    assert_eq!(sel(&[name], &[], true), vec![name.to_string()]);
    assert!(sel(&["tri/front"], &[], true).is_empty());
    // Regex: search, or a full match with --exact.
    assert_eq!(
        sel(&["re:threads-[2-9]/msaa-4/pass-tiled$"], &[], false).len(),
        4
    );
    assert!(sel(&["re:threads-4"], &[], true).is_empty());
    assert_eq!(sel(&["re:grid/.*"], &[], true).len(), 2);
    let err = Filter::new(&["re:("], &[], false).unwrap_err();
    assert!(err.to_string().contains("re:("), "{err}");
}

#[test]
fn shard_parsing() {
    assert_eq!(
        "2/4".parse::<Shard>(),
        Ok(Shard {
            index: 2,
            count: 4,
            mode: ShardMode::Hash
        })
    );
    assert_eq!("count:1/3".parse::<Shard>().unwrap().mode, ShardMode::Count);
    assert_eq!("hash:3/3".parse::<Shard>().unwrap().to_string(), "3/3");
    for (bad, why) in [
        ("0/4", "numbered from 1"),
        ("5/4", "between 1 and 4"),
        ("1/0", "at least 1"),
        ("1", "expected I/N"),
        ("a/4", "not a positive whole number"),
        ("-1/4", "not a positive whole number"),
        ("1/99999999999", "too large"),
    ] {
        let err = bad.parse::<Shard>().unwrap_err().to_string();
        assert!(err.contains(bad) && err.contains(why), "{bad}: {err}");
    }
}

#[test]
fn hash_shards_ignore_filters() {
    // A case's shard depends on its name alone.
    let suite = small();
    let shard: Shard = "2/3".parse().unwrap();
    let everything = names(&suite.select(&Filter::all(), Some(shard)));
    let filter = Filter::new(&["tri/"], &[], false).unwrap();
    let filtered = names(&suite.select(&filter, Some(shard)));
    let expected: Vec<String> = everything
        .into_iter()
        .filter(|n| n.contains("tri/"))
        .collect();
    assert_eq!(filtered, expected);
}

proptest! {
    #[test]
    fn shards_partition_the_list(
        list in proptest::collection::hash_set("[a-z0-9/-]{1,24}", 0..200),
        count in 1u32..20,
        round_robin in any::<bool>(),
    ) {
        let list: Vec<String> = list.into_iter().collect();
        let mode = if round_robin { ShardMode::Count } else { ShardMode::Hash };
        let mut seen: Vec<(usize, u32)> = Vec::new();
        for index in 1..=count {
            let shard = Shard { index, count, mode };
            let part = shard.select(list.iter().enumerate().collect(), |(_, n)| n.as_str());
            // Each shard keeps list order.
            prop_assert!(part.windows(2).all(|w| w[0].0 < w[1].0));
            seen.extend(part.into_iter().map(|(i, _)| (i, index)));
        }
        seen.sort();
        let indices: Vec<usize> = seen.iter().map(|&(i, _)| i).collect();
        // Disjoint and complete: every index exactly once.
        prop_assert_eq!(indices, (0..list.len()).collect::<Vec<_>>());
    }
}

/// The shipped manifests load (mesh existence is not checked: the meshes
/// are added separately) and expand to the sizes their comments promise.
#[test]
fn shipped_manifests() {
    let opts = LoadOptions {
        check_meshes: false,
        ..LoadOptions::default()
    };
    let load = |name: &str| match Suite::load_with(&repo(name), opts) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let count = |s: &Suite, prefix: &str| {
        s.cases()
            .iter()
            .filter(|c| c.name.starts_with(prefix))
            .count()
    };

    let default = load("fixtures/default.toml");
    let per_fixture = 4 * 4 * 7;
    assert_eq!(count(&default, "mask/"), per_fixture);
    assert_eq!(count(&default, "box/"), per_fixture);
    assert_eq!(count(&default, "box-glb/"), per_fixture);
    assert_eq!(count(&default, "cornell/"), per_fixture);
    assert_eq!(default.cases().len(), 4 * per_fixture);

    let faults = load("fixtures/faults.toml");
    for kind in FaultKind::ALL {
        let prefix = format!("fault/{kind}/");
        assert!(count(&faults, &prefix) > 0, "{prefix}");
        assert!(faults
            .cases()
            .iter()
            .filter(|c| c.name.starts_with(&prefix))
            .all(|c| c.fixture.source.fault() == Some(kind)));
    }
    assert!(faults
        .cases()
        .iter()
        .all(|c| c.timeout == Duration::from_secs(3)));
    assert!(count(&faults, "box/") > 0);

    // The seed-scale suite: its mesh is generated (vkgate gen-mesh).
    let seed = load("fixtures/seed-scale.toml");
    assert_eq!(seed.cases().len(), 6 * 2);
    assert!(seed
        .cases()
        .iter()
        .all(|c| (c.width, c.height) == (1920, 1080)));

    let bench = load("fixtures/bench.toml");
    let FixtureSource::Grid(g) = &bench.fixtures[0].source else {
        panic!("bench's first fixture is a grid")
    };
    assert!((10_000..100_000).contains(&g.draws()), "{}", g.draws());
    assert_eq!(bench.cases().len(), 5);
    assert!(!bench.bounds.is_empty());
}

proptest! {
    /// Any text handed to the manifest parser gives a suite or an error that
    /// names the file: never a panic.
    #[test]
    fn arbitrary_manifest_text_never_panics(src in "(?s).{0,400}") {
        let path = std::path::Path::new("fuzzed.toml");
        if let Err(e) = Suite::parse(&src, path, LoadOptions {
            check_meshes: false,
            ..LoadOptions::default()
        }) {
            prop_assert!(e.to_string().contains("fuzzed.toml"));
        }
    }

    /// Manifest-shaped text with arbitrary values in known places.
    #[test]
    fn arbitrary_manifest_values_never_panic(
        threads in "[-0-9a-z\",\\[\\] ]{0,12}",
        msaa in "[-0-9a-z\",\\[\\] ]{0,12}",
        res in "[0-9xX\"]{0,12}",
        method in "[a-z-]{0,10}",
    ) {
        let src = format!(
            "[defaults]\nthreads = {threads}\nmsaa = {msaa}\nresolutions = [{res}]\n\
             compare = {{ method = \"{method}\" }}\n[[fixture]]\nname = \"f\"\nmesh = \"m.obj\"\n"
        );
        let path = std::path::Path::new("fuzzed.toml");
        if let Err(e) = Suite::parse(&src, path, LoadOptions {
            check_meshes: false,
            ..LoadOptions::default()
        }) {
            prop_assert!(e.to_string().contains("fuzzed.toml"));
        }
    }
}

#[test]
fn device_bounds_are_absolute_and_skip_cases_the_suite_lacks() {
    let src = "[defaults]\nthreads = [1, 2]\ncompare = { method = \"exact\" }\n[[fixture]]\nname = \"grid\"\nmesh = \"g.obj\"\n";
    let suite = Suite::parse(
        src,
        Path::new("s.toml"),
        LoadOptions {
            check_meshes: false,
            ..LoadOptions::default()
        },
    )
    .unwrap();
    let ok = "[[bound]]\nmetric = \"record\"\ncase = { fixture = \"grid\", threads = 1 }\nat_most = \"3ms\"\n\
              [[bound]]\nmetric = \"gpu\"\ncase = { fixture = \"other\" }\nat_most = \"1ms\"\n";
    let bounds = suite.device_bounds(ok, Path::new("bounds.toml")).unwrap();
    assert_eq!(
        bounds.len(),
        1,
        "the bound on a fixture this suite lacks is left out"
    );
    let ratio = "[[bound]]\nmetric = \"record\"\ncase = { threads = 2 }\nat_most = 0.5\nof = { threads = 1 }\n";
    let err = suite
        .device_bounds(ratio, Path::new("bounds.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bounds.toml") && err.contains("absolute"),
        "{err}"
    );
    let bad = "[[bound]]\nmetric = \"recrd\"\ncase = {}\nat_most = \"1ms\"\n";
    let err = suite
        .device_bounds(bad, Path::new("bounds.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("bounds.toml:2"), "{err}");
}

#[test]
fn a_manifest_that_expands_past_the_cap_is_refused_before_expanding() {
    let threads: Vec<String> = (1..=64).map(|t| t.to_string()).collect();
    let sizes: Vec<String> = (1..=100).map(|s| format!("\"{s}x{s}\"")).collect();
    let views: String = (0..40)
        .map(|i| {
            format!("[[fixture.view]]\nname = \"v{i}\"\nframed = {{ yaw = {i}.0, pitch = 0.0 }}\n")
        })
        .collect();
    let src = format!(
        "[defaults]\nthreads = [{}]\nmsaa = [1, 2, 4, 8]\npasses = \"all\"\nresolutions = [{}]\ncompare = {{ method = \"exact\" }}\n[[fixture]]\nname = \"fault/crash\"\nfault = \"crash\"\n{views}",
        threads.join(", "),
        sizes.join(", ")
    );
    let e = Suite::parse(&src, Path::new("huge.toml"), LoadOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("huge.toml:"), "{msg}");
    assert!(msg.contains("more than 1000000 cases"), "{msg}");
    assert!(msg.contains("adds 7168000"), "{msg}");
}

#[test]
fn detail_is_a_mesh_fixtures_knob() {
    use vkgate_renderer::scene::detail::Detail;
    let src = |detail: &str, source: &str| {
        format!(
            "[defaults]\ncompare = {{ method = \"exact\" }}\n[[fixture]]\nname = \"t\"\n{source}\ndetail = \"{detail}\"\n"
        )
    };
    let mesh = "mesh = \"meshes/tiny.obj\"";
    let parse = |s: String| Suite::parse(&s, &data("inline.toml"), LoadOptions::default());
    let suite = parse(src("0.25", mesh)).unwrap();
    assert_eq!(suite.cases()[0].fixture.detail, Detail::Ratio(0.25));
    assert_eq!(
        parse(src("auto", mesh)).unwrap().cases()[0].fixture.detail,
        Detail::Auto
    );
    let without = Suite::parse(
        &format!(
            "[defaults]\ncompare = {{ method = \"exact\" }}\n[[fixture]]\nname = \"t\"\n{mesh}\n"
        ),
        &data("inline.toml"),
        LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(
        without.cases()[0].fixture.detail,
        Detail::Full,
        "suites stay at full"
    );
    let err = parse(src("2", mesh)).unwrap_err();
    assert!(
        err.to_string().contains("(0, 1]") && err.line == Some(6),
        "{err}"
    );
    let grid = "grid = { mesh = \"meshes/tiny.obj\", columns = 2, rows = 2 }";
    let err = parse(src("auto", grid)).unwrap_err();
    assert!(err.to_string().contains("mesh fixtures only"), "{err}");
}
