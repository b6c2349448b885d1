//! Tests of `report.html` and the comparison with base runs. No timing is
//! asserted: every figure comes from hand-made results.

use super::*;
use crate::stats::SplitMix64;
use vkgate_schema::{
    AttachmentBytes, CaseImages, CaseTimings, DeviceInfo, HostInfo, RunHeader, Samples, ThreadSpan,
    ValidationInfo,
};
use vkgate_schema::{Outcome, Verdict};

fn header() -> RunHeader {
    let mut h = RunHeader::new();
    h.vkgate_version = "0.1.0".into();
    h.vkgate_commit = Some("0123456789abcdef0123456789abcdef01234567".into());
    h.started_at = "2024-05-01T12:00:00.000Z".into();
    h.suite = "fixtures/default.toml".into();
    h.device = DeviceInfo {
        name: "llvmpipe (LLVM 17.0.6, 256 bits)".into(),
        uuid: "6d6573613234".into(),
        driver: "lavapipe".into(),
        driver_id: 13,
        driver_version: "24.0.5".into(),
        api_version: "1.3.274".into(),
        vendor_id: 0x10005,
        device_id: 0,
        device_type: "cpu".into(),
    };
    h.validation = ValidationInfo {
        enabled: true,
        sync: true,
        layer_version: Some("1.3.275".into()),
    };
    h.host = HostInfo {
        cpu: "Test CPU".into(),
        cpu_features: String::new(),
        cores: 2,
        os: "linux".into(),
        hostname: "".into(),
    };
    h
}

/// `n` values of `level` times a deterministic factor in `[1-noise, 1+noise]`.
fn noisy(level: f64, noise: f64, n: usize, seed: u64) -> Vec<f64> {
    let mut r = SplitMix64::new(seed);
    (0..n)
        .map(|_| level * (1.0 + noise * (2.0 * r.unit() - 1.0)))
        .collect()
}

/// A run whose cases carry the keys of their names, as a run (or a
/// schema-1 run, when loaded) gives them: the writers read keys, never
/// names.
fn keyed(header: RunHeader, mut cases: Vec<CaseResult>, wall_ms: f64) -> Results {
    for c in cases.iter_mut().filter(|c| c.key.is_none()) {
        c.key = vkgate_schema::CaseKey::from_legacy_name(&c.name);
    }
    Results::new(header, cases, wall_ms)
}

fn timed(name: &str, gpu: Vec<f64>, frame: Vec<f64>, record: Vec<f64>) -> CaseResult {
    let mut c = CaseResult::new(name, Outcome::Pass, Verdict::Pass);
    c.timings = Some(CaseTimings {
        record_ms: record.first().copied().unwrap_or(0.0),
        gpu_ms: gpu.first().copied(),
        cpu_utilisation: Some(1.5),
        samples: Some(Samples {
            gpu_ms: gpu,
            frame_ms: frame,
            record_ms: record,
            ..Samples::default()
        }),
        ..CaseTimings::default()
    });
    c
}

/// Cases at 1, 2 and 4 threads of `mask/front/256x256/msaa-1/pass-tiled`,
/// one `pass-baseline` case, a failure with a hostile name, an expected
/// failure and two cases with odd timings.
fn sample_run() -> Results {
    let mut cases = Vec::new();
    for (i, t) in [1u32, 2, 4].into_iter().enumerate() {
        let rec = 8.0 / f64::from(t) * 1.05;
        let mut c = timed(
            &format!("mask/front/256x256/threads-{t}/msaa-1/pass-tiled"),
            noisy(3.0, 0.01, 5, i as u64),
            noisy(12.0 / f64::from(t).sqrt(), 0.01, 5, 10 + i as u64),
            noisy(rec, 0.2, 5, 20 + i as u64),
        );
        if let Some(tm) = c.timings.as_mut() {
            tm.threads = (0..t)
                .map(|k| {
                    ThreadSpan::new(
                        format!("{}", 100 + k),
                        "0x1",
                        k * 4,
                        4,
                        0.1 * f64::from(k),
                        rec + 0.1 * f64::from(k),
                    )
                })
                .collect();
            tm.gpu_segments.insert("pass".into(), 2.5);
        }
        c.attachment_bytes = Some(AttachmentBytes::new(0, 256 * 1024));
        cases.push(c);
    }
    let mut base = timed(
        "mask/front/256x256/threads-1/msaa-1/pass-baseline",
        noisy(4.0, 0.01, 5, 40),
        noisy(13.0, 0.01, 5, 41),
        noisy(8.0, 0.01, 5, 42),
    );
    base.attachment_bytes = Some(AttachmentBytes::new(0, 512 * 1024));
    cases.push(base);

    let mut evil = CaseResult::new(
        "evil/<&>\"/64x64/threads-1/msaa-1/pass-load",
        Outcome::Fail,
        Verdict::Regression,
    );
    evil.message = "image: 3 pixels differ <script>alert('x')</script> & more".into();
    evil.metrics.insert("flip_mean".into(), 0.5);
    evil.metrics.insert("psnr".into(), f64::INFINITY);
    evil.images = CaseImages {
        picture: None,
        actual: Some("images/evil.actual.png".into()),
        reference: Some("images/evil.ref.png".into()),
        diff: Some("images/evil.diff.png".into()),
    };
    cases.push(evil);

    let mut xfail = CaseResult::new(
        "cube/front/64x64/threads-1/msaa-4/pass-dynamic",
        Outcome::Fail,
        Verdict::ExpectedFail,
    );
    xfail.expected = Some(Outcome::Fail);
    xfail.message = "image: 12 pixels differ".into();
    cases.push(xfail);

    // Odd data: NaN samples, no timings at all, a name with no pattern.
    cases.push(timed(
        "cube/front/64x64/threads-2/msaa-4/pass-dynamic",
        vec![f64::NAN, f64::NAN],
        vec![],
        vec![f64::NAN],
    ));
    cases.push(CaseResult::new("weird", Outcome::Skip, Verdict::Skip));
    keyed(header(), cases, 1234.0)
}

/// The report's options with its comparison against `bases` made, as
/// `vkgate report` makes it (header differences shown, not refused).
fn compared(run: &Results, bases: &[Results]) -> ReportOptions {
    let opts = CompareOptions {
        allow_mismatch: true,
        ..CompareOptions::default()
    };
    ReportOptions {
        compared: crate::writers::Compared::of(run, bases, &opts).ok(),
        ..ReportOptions::default()
    }
}

fn parse(html: &str) -> roxmltree::Document<'_> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    roxmltree::Document::parse_with_options(html, opts)
        .unwrap_or_else(|e| panic!("report.html is not well-formed XML: {e}"))
}

fn svg_count(doc: &roxmltree::Document<'_>) -> usize {
    doc.descendants()
        .filter(|n| n.is_element() && n.tag_name().name() == "svg")
        .count()
}

#[test]
fn html_is_xhtml_with_the_expected_charts() {
    let html = render_html(&sample_run(), &[], &ReportOptions::default());
    let doc = parse(&html);
    assert!(html.starts_with("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\""));
    assert_eq!(
        doc.root_element().tag_name().namespace(),
        Some("http://www.w3.org/1999/xhtml")
    );
    // Table 2: a speedup chart and a recording timeline for the tiled group;
    // pass configurations: one bar chart (tiled and baseline); no accuracy
    // chart (no ground-truth metric); the evil and cube groups have no time.
    assert_eq!(svg_count(&doc), 3, "{html}");
    assert_eq!(html.matches("<svg").count(), 3);
    assert!(html.contains("Table 1: frame rate and CPU usage per device"));
    assert!(html.contains("Table 2: recording against threads"));
    assert!(html.contains("No ground-truth error measured in this run."));
    assert!(html.contains("<h3><code>mask/front/256x256/threads-*/msaa-1/pass-tiled</code></h3>"));
    assert!(html.contains("No base run given"));
    // 4 recording threads at the largest thread count.
    assert!(html.contains("recording threads at 4 threads"));
}

#[test]
fn html_escapes_names_and_messages() {
    let html = render_html(&sample_run(), &[], &ReportOptions::default());
    parse(&html);
    assert!(html.contains("evil/&lt;&amp;&gt;&quot;/64x64/threads-1/msaa-1/pass-load"));
    assert!(!html.contains("<&>"));
    assert!(!html.contains("<script>"));
    assert!(html.contains("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; more"));
    // Images by relative path; regression listed before the expected fail.
    assert!(html.contains("<img src=\"images/evil.actual.png\""));
    assert!(html.contains("<img src=\"images/evil.diff.png\""));
    let reg = html.find("<span class=\"bad\">regression</span>").unwrap();
    let xfail = html.find(">expected-fail</span>").unwrap();
    assert!(reg < xfail);
}

#[test]
fn html_table2_figures() {
    let mut run = sample_run();
    // The cube's expected failure timed too, so that cube has two timed
    // thread counts.
    let timings = run.cases[6].timings.clone();
    let xfail = run
        .cases
        .iter_mut()
        .find(|c| c.name == "cube/front/64x64/threads-1/msaa-4/pass-dynamic")
        .unwrap();
    xfail.timings = timings;
    let html = render_html(&run, &[], &ReportOptions::default());
    // Two groups: mask (1, 2, 4 threads, every thread with chunks) and cube
    // (1, 2 threads, no per-thread timings): only mask is charted, and the
    // page says why cube is not.
    let table = &html[html.find("id=\"table2\"").unwrap()..html.find("id=\"accuracy\"").unwrap()];
    assert_eq!(table.matches("<tr><td class=\"n\">").count(), 3, "{table}");
    assert!(!table.contains("<h3><code>cube/front/64x64/threads-*/msaa-4/pass-dynamic</code></h3>"));
    assert!(table.contains(
        "1 of 2 configurations are left out: at some thread count the mesh has fewer chunks than threads"
    ));
    // threads, then the threads that recorded: every one here.
    for t in [1, 2, 4] {
        assert!(
            table.contains(&format!(
                "<tr><td class=\"n\">{t}</td><td class=\"n\">{t}</td>"
            )),
            "{table}"
        );
    }
    // The stability section flags the 20 %-noise record times.
    assert!(html.contains("too noisy to gate"));
}

/// The pool does not wait for a thread that comes after every piece is
/// claimed: a frame of 4 threads recorded by 3 is charted, and says so.
#[test]
fn html_table2_charts_a_frame_recorded_by_fewer_threads_than_given() {
    let mut run = sample_run();
    let four = run
        .cases
        .iter_mut()
        .find(|c| c.name.contains("threads-4/"))
        .unwrap();
    let t = four.timings.as_mut().unwrap();
    // Thread 103 came late: 100 took its chunks as a second piece.
    t.threads[3].thread = "100".into();
    t.samples.as_mut().unwrap().recording_threads = vec![3.0, 3.0, 4.0, 3.0, 2.0];
    let html = render_html(&run, &[], &ReportOptions::default());
    let table = &html[html.find("id=\"table2\"").unwrap()..html.find("id=\"accuracy\"").unwrap()];
    assert!(table.contains("<h3><code>mask/front/256x256/threads-*/msaa-1/pass-tiled</code></h3>"));
    assert!(
        table.contains("<tr><td class=\"n\">4</td><td class=\"n\">3</td>"),
        "{table}"
    );
    // Without per-frame counts, the spans' distinct threads.
    forget_recording_counts(&mut run);
    let html = render_html(&run, &[], &ReportOptions::default());
    assert!(html.contains("<tr><td class=\"n\">4</td><td class=\"n\">3</td>"));
}

fn forget_recording_counts(run: &mut Results) {
    for c in &mut run.cases {
        if let Some(s) = c.timings.as_mut().and_then(|t| t.samples.as_mut()) {
            s.recording_threads.clear();
        }
    }
}

#[test]
fn html_scatter_with_ground_truth_and_pareto_front() {
    let mut run = sample_run();
    for (c, err) in run.cases.iter_mut().zip([0.02, 0.05, 0.01, 0.01]) {
        c.metrics.insert("ground_truth_flip_mean".into(), err);
    }
    let bases = [sample_run()];
    let html = render_html(&run, &bases, &compared(&run, &bases));
    let doc = parse(&html);
    assert_eq!(svg_count(&doc), 4);
    assert!(!html.contains("No ground-truth error measured"));
    assert!(html.contains("mean FLIP error against the ground truth against GPU time"));
    assert!(html.contains("<td>front</td>"));
}

#[test]
fn html_with_bases_shows_moved_cases() {
    let base = sample_run();
    let mut run = sample_run();
    // The 1-thread tiled case gets 2x slower on the GPU.
    let s = run.cases[0]
        .timings
        .as_mut()
        .unwrap()
        .samples
        .as_mut()
        .unwrap();
    s.gpu_ms = noisy(6.0, 0.01, 5, 99);
    let mut other = base.clone();
    other.header.device.driver_version = "25.0.0".into();
    let bases = [base.clone(), base, other];
    let html = render_html(&run, &bases, &compared(&run, &bases));
    parse(&html);
    assert!(html.contains("differs in device.driver_version"));
    assert!(html.contains("slower (regression)"));
    assert!(html.contains(
        "<code>mask/front/256x256/threads-1/msaa-1/pass-tiled</code></td><td>gpu_ms</td>"
    ));
}

#[test]
fn odd_runs_do_not_panic() {
    let empty = keyed(RunHeader::default(), vec![], 0.0);
    let html = render_html(&empty, &[], &ReportOptions::default());
    parse(&html);
    assert!(html.contains("No configuration ran at more than one thread count."));
    // All NaN and infinite timings.
    let mut c = timed(
        "a/b/1x1/threads-1/msaa-1/pass-tiled",
        vec![f64::NAN],
        vec![f64::INFINITY],
        vec![-1.0],
    );
    c.metrics.insert("ground_truth_rmse".into(), f64::NAN);
    let mut d = c.clone();
    d.name = "a/b/1x1/threads-2/msaa-1/pass-tiled".into();
    d.timings.as_mut().unwrap().threads = vec![ThreadSpan::new("1", "p", 0, 1, f64::NAN, 1.0)];
    // A group of one pass configuration: one bar.
    let one = timed(
        "z/v/2x2/threads-1/msaa-1/pass-tiled",
        vec![1.0, 1.1, 1.2],
        vec![],
        vec![],
    );
    let html = render_html(
        &keyed(header(), vec![one.clone()], 1.0),
        &[],
        &ReportOptions::default(),
    );
    assert_eq!(svg_count(&parse(&html)), 1);
    let r = keyed(header(), vec![c, d, one], f64::NAN);
    let html = render_html(
        &r,
        std::slice::from_ref(&r),
        &compared(&r, std::slice::from_ref(&r)),
    );
    parse(&html);
    assert!(!html.contains("chart not drawn"), "{html}");
    let html = render_html(
        &r,
        std::slice::from_ref(&empty),
        &compared(&r, std::slice::from_ref(&empty)),
    );
    parse(&html);
}

/// A run of one case whose samples are `gpu`.
fn one_case(name: &str, gpu: Vec<f64>) -> Results {
    keyed(header(), vec![timed(name, gpu, vec![], vec![])], 1.0)
}

/// Identical builds over many metrics: the report is the unit. A run and
/// three bases of 300 cases drawn alike: tested one by one at 95 %, some
/// metrics move; as the report's family, none does, and it does not alarm.
#[test]
fn identical_builds_over_many_metrics_do_not_alarm_the_report() {
    let name = |i: usize| format!("m/f/8x8/threads-{}/msaa-1/pass-tiled", i + 1);
    let run_of = |seed: u64| {
        let cases = (0..300)
            .map(|i| {
                timed(
                    &name(i),
                    noisy(10.0, 0.3, 5, seed * 1000 + i as u64),
                    vec![],
                    vec![],
                )
            })
            .collect();
        keyed(header(), cases, 1.0)
    };
    let bases = [run_of(1), run_of(2), run_of(3)];
    let run = run_of(4);
    let c = compare_with_bases(&run, &bases, &CompareOptions::default()).unwrap();
    assert_eq!(c.family, 300);
    assert!((c.confidence - (1.0 - 0.05 / 300.0)).abs() < 1e-12);
    assert!(
        c.moved().is_empty() && !c.is_regression(),
        "{:?}",
        c.moved()
    );
    // The same metrics one by one at 95 %, as the gate judged before.
    let samples = |r: &Results, i: usize| metric_samples(r.case(&name(i)).unwrap(), "gpu_ms");
    let singly = (0..300)
        .filter(|&i| {
            let base: Vec<Vec<f64>> = bases.iter().map(|b| samples(b, i)).collect();
            let base: Vec<&[f64]> = base.iter().map(Vec::as_slice).collect();
            stats::compare_runs(&samples(&run, i), &base, 0.05)
                .is_some_and(|d| d.moved != Moved::Unchanged)
        })
        .count();
    assert!(
        singly > 0,
        "one by one, some metric moves: the family is what holds"
    );
}

/// A timing under its metric's resolution (an 8 → 24 µs record time) is
/// compared and shown, never gated.
#[test]
fn a_metric_under_its_resolution_is_shown_never_gated() {
    let case = |ms: f64, seed| {
        one_case_record(
            "m/f/8x8/threads-1/msaa-1/pass-tiled",
            noisy(ms, 0.02, 20, seed),
        )
    };
    let bases = [case(0.008, 1), case(0.008, 2), case(0.008, 3)];
    let c = compare_with_bases(&case(0.024, 4), &bases, &CompareOptions::default()).unwrap();
    let d = &c.deltas[0];
    assert_eq!(
        (d.metric, d.moved, d.gated),
        ("record_ms", Moved::Slower, false),
        "{d:?}"
    );
    assert_eq!(c.family, 0);
    assert!(!c.is_regression());
    assert!(comparison_markdown(&c).contains("(below the resolution: not gated)"));
    // At 80 µs the same tripling is gated.
    let bases = [case(0.08, 1), case(0.08, 2), case(0.08, 3)];
    let c = compare_with_bases(&case(0.24, 4), &bases, &CompareOptions::default()).unwrap();
    assert!(c.deltas[0].gated && c.is_regression(), "{:?}", c.deltas);
}

/// A run of one case whose record-time samples are `record`.
fn one_case_record(name: &str, record: Vec<f64>) -> Results {
    keyed(header(), vec![timed(name, vec![], vec![], record)], 1.0)
}

#[test]
fn clear_slowdown_is_slower_and_regressed() {
    let bases: Vec<Results> = [1, 11, 12]
        .map(|seed| {
            one_case(
                "m/f/8x8/threads-1/msaa-1/pass-tiled",
                noisy(10.0, 0.02, 20, seed),
            )
        })
        .into();
    let run = one_case(
        "m/f/8x8/threads-1/msaa-1/pass-tiled",
        noisy(20.0, 0.02, 20, 2),
    );
    let c = compare_with_bases(&run, &bases, &CompareOptions::default()).unwrap();
    assert_eq!(c.deltas.len(), 1);
    let d = &c.deltas[0];
    assert_eq!(d.metric, "gpu_ms");
    assert_eq!(d.moved, Moved::Slower, "{d:?}");
    assert!(d.lo > 1.8 && d.hi < 2.2, "{d:?}");
    assert!(c.regressed(1.10));
    assert!(c.is_regression());
    assert!(!c.regressed(3.0));
}

#[test]
fn identical_samples_are_unchanged() {
    let s = noisy(10.0, 0.05, 20, 3);
    let base = one_case("m/f/8x8/threads-1/msaa-1/pass-tiled", s.clone());
    let run = one_case("m/f/8x8/threads-1/msaa-1/pass-tiled", s);
    let bases = [base.clone(), base.clone(), base];
    let c = compare_with_bases(&run, &bases, &CompareOptions::default()).unwrap();
    assert_eq!(c.deltas.len(), 1);
    assert_eq!(c.deltas[0].moved, Moved::Unchanged);
    assert!(c.moved().is_empty());
    assert!(!c.regressed(1.10));
}

#[test]
fn header_mismatch_refuses_unless_allowed() {
    let base = one_case("x", noisy(10.0, 0.02, 5, 1));
    for (field, change) in [
        (
            "device.uuid",
            (|h: &mut RunHeader| h.device.uuid = "ffff".into()) as fn(&mut RunHeader),
        ),
        ("device.name", |h| h.device.name = "Other GPU".into()),
        ("device.driver_version", |h| {
            h.device.driver_version = "1.2.3".into()
        }),
        ("validation.enabled", |h| h.validation.enabled = false),
    ] {
        let mut run = base.clone();
        change(&mut run.header);
        let e = compare_with_bases(
            &run,
            std::slice::from_ref(&base),
            &CompareOptions::default(),
        )
        .unwrap_err();
        assert_eq!(e.field, field);
        assert_eq!(e.base_index, 1);
        let msg = e.to_string();
        assert!(
            msg.contains(field) && msg.contains(&e.run) && msg.contains(&e.base),
            "{msg}"
        );
        let allowed = CompareOptions {
            allow_mismatch: true,
            ..CompareOptions::default()
        };
        let c = compare_with_bases(&run, std::slice::from_ref(&base), &allowed).unwrap();
        assert_eq!(c.mismatches.len(), 1);
        assert_eq!(c.mismatches[0].field, field);
    }
    let e = {
        let mut run = base.clone();
        run.header.device.driver_version = "1.2.3".into();
        compare_with_bases(&run, &[base], &CompareOptions::default()).unwrap_err()
    };
    assert_eq!(
        e.to_string(),
        "the run and base run 1 differ in device.driver_version: `1.2.3` (run) vs `24.0.5` \
         (base); compare anyway with --allow-mismatch"
    );
}

#[test]
fn too_few_samples_are_not_comparable() {
    let base = one_case("m/f/8x8/threads-1/msaa-1/pass-tiled", vec![10.0]);
    let run = one_case("m/f/8x8/threads-1/msaa-1/pass-tiled", vec![30.0]);
    let c = compare_with_bases(&run, &[base], &CompareOptions::default()).unwrap();
    assert!(c.deltas.is_empty());
    assert_eq!(c.not_comparable.len(), 1);
    assert!(c.not_comparable[0]
        .reason
        .contains("have 1 (run) and 1 (base)"));
    assert!(!c.regressed(1.0));
    // Missing timings: nothing to compare, no panic.
    let a = keyed(
        header(),
        vec![CaseResult::new("a", Outcome::Pass, Verdict::Pass)],
        0.0,
    );
    let c = compare_with_bases(&a, std::slice::from_ref(&a), &CompareOptions::default()).unwrap();
    assert!(c.deltas.is_empty() && c.not_comparable.is_empty());
    let c = compare_with_bases(&a, &[], &CompareOptions::default()).unwrap();
    assert_eq!(c.only_in_run, vec!["a".to_owned()]);
}

#[test]
fn comparison_markdown_snapshot() {
    let name = |t: u32| format!("mask/front/256x256/threads-{t}/msaa-1/pass-tiled");
    let base = keyed(
        header(),
        vec![
            timed(
                &name(1),
                noisy(10.0, 0.02, 20, 1),
                noisy(20.0, 0.02, 20, 2),
                vec![],
            ),
            timed(&name(2), noisy(10.0, 0.02, 20, 3), vec![], vec![5.0]),
            timed(&name(4), noisy(10.0, 0.02, 20, 4), vec![], vec![]),
            CaseResult::new("gone/a/1x1", Outcome::Pass, Verdict::Pass),
        ],
        1.0,
    );
    let mut run = keyed(
        header(),
        vec![
            timed(
                &name(1),
                noisy(15.0, 0.02, 20, 5),
                noisy(20.0, 0.02, 20, 6),
                vec![],
            ),
            timed(&name(2), noisy(7.0, 0.02, 20, 7), vec![], vec![5.5]),
            timed(&name(4), noisy(10.5, 0.02, 20, 8), vec![], vec![]),
            CaseResult::new("new|case/a/1x1", Outcome::Pass, Verdict::Pass),
        ],
        1.0,
    );
    run.header.validation.sync = false;
    let opts = CompareOptions {
        allow_mismatch: true,
        ..CompareOptions::default()
    };
    let c = compare_with_bases(&run, &[base.clone(), base.clone(), base], &opts).unwrap();
    insta::assert_snapshot!("comparison_markdown", comparison_markdown(&c));
}

/// The false alarm of back-to-back identical runs: each run's samples are
/// tight, but its median moves by 10 % from run to run. Against one base
/// run that shift looked like a regression; now it cannot be gated, and
/// against base runs that show the shift it is noise.
#[test]
fn a_run_to_run_shift_is_not_a_regression() {
    let name = "m/f/8x8/threads-1/msaa-1/pass-tiled";
    let run = one_case(name, noisy(11.0, 0.01, 20, 21));
    let one = [one_case(name, noisy(10.0, 0.01, 20, 22))];
    let c = compare_with_bases(&run, &one, &CompareOptions::default()).unwrap();
    assert!(c.deltas.is_empty(), "{:?}", c.deltas);
    assert!(!c.is_regression());
    assert!(
        c.not_comparable[0]
            .reason
            .starts_with("noise too large to gate"),
        "{:?}",
        c.not_comparable
    );
    let spread: Vec<Results> = [(10.0, 23), (11.5, 24), (10.4, 25)]
        .map(|(m, seed)| one_case(name, noisy(m, 0.01, 20, seed)))
        .into();
    let c = compare_with_bases(&run, &spread, &CompareOptions::default()).unwrap();
    assert!(!c.is_regression());
    assert!(c.moved().is_empty(), "{:?}", c.deltas);
}

/// Bases whose medians spread so far that no slowdown under 50 % could be
/// seen: the gate says so instead of calling the case unchanged.
#[test]
fn noise_that_hides_any_slowdown_is_not_called_unchanged() {
    let name = "m/f/8x8/threads-1/msaa-1/pass-tiled";
    let run = one_case(name, noisy(10.0, 0.01, 20, 31));
    let wild: Vec<Results> = [(6.0, 32), (10.0, 33), (16.0, 34)]
        .map(|(m, seed)| one_case(name, noisy(m, 0.01, 20, seed)))
        .into();
    let c = compare_with_bases(&run, &wild, &CompareOptions::default()).unwrap();
    assert!(c.deltas.is_empty(), "{:?}", c.deltas);
    let reason = &c.not_comparable[0].reason;
    assert!(
        reason.starts_with("noise too large to gate: the base runs' medians spread by"),
        "{reason}"
    );
    assert!(comparison_markdown(&c).contains("**NOT GATED**"));
}

#[test]
fn the_verdict_comes_first() {
    let mut run = sample_run();
    let html = render_html(&run, &[], &ReportOptions::default());
    let failed = !crate::gate::judge::RunVerdict::of_with(&run, false, None).passed();
    assert!(failed, "the sample run has a regression");
    let banner = html.find("class=\"banner").expect("a banner");
    assert!(
        banner < html.find("<h2 id=\"run\">").unwrap(),
        "before everything"
    );
    assert_eq!(html.contains("<strong>FAILED</strong>"), failed);
    run.cases.retain(|c| !c.verdict.is_regression(false));
    let html = render_html(&run, &[], &ReportOptions::default());
    assert!(html.contains("<strong>PASSED</strong>"), "{html}");
}

#[test]
fn failures_are_grouped_by_cause_with_captions_legend_reference_and_rerun_command() {
    let mut cases = vec![];
    for (t, pixels) in [(1, 40), (2, 41), (4, 40), (8, 39)] {
        let mut c = CaseResult::new(
            format!("box/front/256x256/threads-{t}/msaa-4/pass-tiled"),
            Outcome::Fail,
            Verdict::Regression,
        );
        c.message = format!("envelope: {pixels} pixels outside the envelope (limit 24)");
        c.reference_file = Some("reference-images/box/front/256x256/msaa-4.png".into());
        c.metrics
            .insert("envelope_failing_pixels".into(), f64::from(pixels));
        c.images = CaseImages {
            picture: None,
            actual: Some(format!("artifacts/box-{t}/actual.png")),
            reference: Some(format!("artifacts/box-{t}/reference.png")),
            diff: Some(format!("artifacts/box-{t}/diff.png")),
        };
        cases.push(c);
    }
    let mut other = CaseResult::new(
        "mask/front/256x256/threads-1/msaa-1/pass-tiled",
        Outcome::Crash,
        Verdict::Regression,
    );
    other.message = "worker died: signal 11 (SIGSEGV)".into();
    cases.push(other);
    let run = keyed(header(), cases, 10.0);
    let html = render_html(&run, &[], &ReportOptions::default());
    parse(&html);
    let failures =
        &html[html.find("id=\"failures\"").unwrap()..html.find("id=\"comparison\"").unwrap()];
    assert!(
        failures.contains("5 cases in 2 groups by cause"),
        "{failures}"
    );
    // The four envelope failures are one group, the larger one first.
    let group1 = failures.find("id=\"group-1\"").unwrap();
    let group2 = failures.find("id=\"group-2\"").unwrap();
    assert!(failures[group1..group2].contains("fail: 4 cases"));
    assert!(failures[group2..].contains("crash: 1 case"));
    assert!(failures[group1..group2]
        .contains("reference <code>reference-images/box/front/256x256/msaa-4.png</code>"));
    // Only the first case's pictures, captioned; the legend is the envelope's.
    assert_eq!(failures[group1..group2].matches("<img ").count(), 3);
    assert!(failures.contains("<figcaption>actual: this run&#39;s picture</figcaption>"));
    assert!(failures.contains("blue: outside it but inside a neighbour"));
    assert!(failures.contains(
        "vkgate run fixtures/default.toml --exact box/front/256x256/threads-1/msaa-4/pass-tiled"
    ));
    // Failures come before every performance section.
    assert!(html.find("id=\"failures\"").unwrap() < html.find("id=\"table1\"").unwrap());
    assert!(html.find("class=\"banner").unwrap() < html.find("id=\"failures\"").unwrap());
}
