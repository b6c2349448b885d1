//! The statistics against known values and properties.

use super::*;
use proptest::prelude::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn median_percentile_of_known_sets() {
    // odd: sorted 1 2 3 4 5 → 3
    assert_eq!(median(&[5.0, 1.0, 4.0, 2.0, 3.0]), Some(3.0));
    // even: (2 + 3) / 2 = 2.5
    assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
    // 1..=10: rank 0.95 * 9 = 8.55 → 9 + 0.55 * (10 - 9) = 9.55 (numpy: 9.55)
    let one_to_ten: Vec<f64> = (1..=10).map(f64::from).collect();
    assert!(close(p95(&one_to_ten).unwrap(), 9.55, 1e-12));
    // rank 0.25 * 9 = 2.25 → 3.25
    assert!(close(percentile(&one_to_ten, 25.0).unwrap(), 3.25, 1e-12));
    assert_eq!(percentile(&one_to_ten, 0.0), Some(1.0));
    assert_eq!(percentile(&one_to_ten, 100.0), Some(10.0));
    assert_eq!(percentile(&one_to_ten, 150.0), Some(10.0)); // clamped
    assert_eq!(min(&one_to_ten), Some(1.0));
    assert_eq!(max(&one_to_ten), Some(10.0));
    assert_eq!(mean(&one_to_ten), Some(5.5));
}

#[test]
fn stddev_and_cv_of_a_known_set() {
    // 2 4 4 4 5 5 7 9: mean 5, squared deviations 9+1+1+1+0+0+4+16 = 32,
    // sample variance 32/7, stddev sqrt(32/7) = 2.138089935..., cv = 0.427617987...
    let xs = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
    assert!(close(stddev(&xs).unwrap(), (32.0f64 / 7.0).sqrt(), 1e-12));
    assert!(close(cv(&xs).unwrap(), 0.427_617_987, 1e-9));
    let s = Summary::of(&xs).unwrap();
    // median (4 + 5)/2 = 4.5; p95 rank 0.95*7 = 6.65 → 7 + 0.65*2 = 8.3
    assert_eq!(
        (s.n, s.median, s.min, s.max, s.mean),
        (8, 4.5, 2.0, 9.0, 5.0)
    );
    assert!(close(s.p95, 8.3, 1e-12));
    assert_eq!(stddev(&[1.0]), None);
    assert_eq!(Summary::of(&[1.0]).unwrap().cv, None);
}

#[test]
fn empty_and_nan() {
    assert_eq!(median(&[]), None);
    assert_eq!(Summary::of(&[]), None);
    assert_eq!(Summary::of(&[f64::NAN, f64::NAN]), None);
    assert_eq!(bootstrap_median_ci(&[], 0.95, 100, 1), None);
    // NaNs are dropped: median of 1 2 3
    assert_eq!(median(&[f64::NAN, 3.0, 1.0, f64::NAN, 2.0]), Some(2.0));
    assert_eq!(percentile(&[1.0], f64::NAN), None);
    let s = Summary::of(&[1.0, f64::NAN, 3.0]).unwrap();
    assert_eq!(s.n, 2);
}

#[test]
fn splitmix64_reference_values() {
    // First outputs of splitmix64 seeded with 0 (the reference sequence).
    let mut r = SplitMix64::new(0);
    assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
    assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
}

#[test]
fn bootstrap_is_deterministic() {
    let xs = [10.2, 9.8, 10.5, 11.0, 9.9, 10.1, 10.7, 12.3, 10.0, 9.7];
    let a = bootstrap_median_ci(&xs, 0.95, 2000, 42).unwrap();
    let b = bootstrap_median_ci(&xs, 0.95, 2000, 42).unwrap();
    assert_eq!(a, b);
    let m = median(&xs).unwrap();
    assert!(a.0 <= m && m <= a.1, "{a:?} around {m}");
    assert!(a.0 >= 9.7 && a.1 <= 12.3);
    let r1 = ratio_ci(&xs, &xs[..7], 0.95, 500, 7).unwrap();
    let r2 = ratio_ci(&xs, &xs[..7], 0.95, 500, 7).unwrap();
    assert_eq!(r1, r2);
}

/// `n` values of `level` times a deterministic uniform factor in
/// `[1 - noise, 1 + noise]`.
fn noisy(level: f64, noise: f64, n: usize, seed: u64) -> Vec<f64> {
    let mut r = SplitMix64::new(seed);
    (0..n)
        .map(|_| level * (1.0 + noise * (2.0 * r.unit() - 1.0)))
        .collect()
}

#[test]
fn noise_does_not_fail_a_bound() {
    // a = b scaled by 1.03 with ±20 % noise, 20 samples each: not a
    // failure of `a <= 1.0 * b` at a 5 % minimum effect.
    let b = noisy(10.0, 0.2, 20, 1);
    let a: Vec<f64> = noisy(10.0, 0.2, 20, 1001)
        .iter()
        .map(|x| x * 1.03)
        .collect();
    let c = check_relative_bound(
        Measured::new("a", &a),
        Measured::new("b", &b),
        1.0,
        0.05,
        0.95,
    );
    assert_ne!(c.verdict, BoundVerdict::Exceeded, "{}", c.message);
}

#[test]
fn false_failure_rate_under_noise() {
    // The same scenario over 100 fixed seeds. The rule is a 95 % interval
    // plus an effect size, so a true excess of 3 % (under the 5 % effect)
    // still fails now and then when a draw happens to look like ~10 %;
    // this pins how often (deterministic: the seeds are fixed).
    let mut exceeded = 0;
    for seed in 0..100 {
        let b = noisy(10.0, 0.2, 20, seed);
        let a: Vec<f64> = noisy(10.0, 0.2, 20, seed + 1000)
            .iter()
            .map(|x| x * 1.03)
            .collect();
        let c = check_relative_bound(
            Measured::new("a", &a),
            Measured::new("b", &b),
            1.0,
            0.05,
            0.95,
        );
        exceeded += usize::from(c.verdict == BoundVerdict::Exceeded);
    }
    eprintln!("exceeded {exceeded} / 100");
    // 3 / 100 at the time of writing; more than 5 means the rule got looser.
    assert!(exceeded <= 5, "{exceeded} / 100 false failures");
}

#[test]
fn clear_regression_fails() {
    // a = 2 x b with 2 % noise: ratio ~2, far past 1.0 * 1.05, interval tight.
    let b = noisy(5.0, 0.02, 15, 3);
    let a = noisy(10.0, 0.02, 15, 4);
    let c = check_relative_bound(
        Measured::new("frame(new)", &a),
        Measured::new("frame(old)", &b),
        1.0,
        0.05,
        0.95,
    );
    assert_eq!(c.verdict, BoundVerdict::Exceeded, "{}", c.message);
    assert!(c.lo > 1.9 && c.hi < 2.1, "{}", c.message);
    assert!(c.message.starts_with("frame(new) = "), "{}", c.message);
    assert!(
        c.message.contains("> bound 1 (+5 % effect)"),
        "{}",
        c.message
    );
}

#[test]
fn message_format() {
    // record(threads=4) ≈ 3.10 ms vs record(threads=1) ≈ 7.90 ms, bound 0.35
    let a = [3.05, 3.10, 3.15, 3.08, 3.12];
    let b = [7.85, 7.90, 7.95, 7.88, 7.92];
    let c = check_relative_bound(
        Measured::new("record(threads=4)", &a),
        Measured::new("record(threads=1)", &b),
        0.35,
        0.05,
        0.95,
    );
    // 3.10 / 7.90 = 0.3924
    assert_eq!(c.verdict, BoundVerdict::Exceeded);
    assert!(
        c.message.starts_with(
            "record(threads=4) = 3.10 ms vs record(threads=1) = 7.90 ms: ratio 0.392 ["
        ),
        "{}",
        c.message
    );
    assert!(
        c.message.ends_with("] > bound 0.35 (+5 % effect)"),
        "{}",
        c.message
    );
    // the same at a bound of 0.5 is within
    let w = check_relative_bound(
        Measured::new("x", &a),
        Measured::new("y", &b),
        0.5,
        0.05,
        0.95,
    );
    assert_eq!(w.verdict, BoundVerdict::Within);
    assert!(w.message.contains("<= bound 0.5"), "{}", w.message);
}

#[test]
fn small_excess_is_within() {
    // ratio 1.03 exactly and noiseless: past bound 1.0 but under 1.05.
    let b = [10.0, 10.0, 10.0, 10.0];
    let a = [10.3, 10.3, 10.3, 10.3];
    let c = check_relative_bound(
        Measured::new("a", &a),
        Measured::new("b", &b),
        1.0,
        0.05,
        0.95,
    );
    assert_eq!(c.verdict, BoundVerdict::Within, "{}", c.message);
}

#[test]
fn too_few_samples_is_inconclusive() {
    let c = check_relative_bound(
        Measured::new("a", &[9.0, 9.1]),
        Measured::new("b", &[1.0, 1.0, 1.0]),
        1.0,
        0.05,
        0.95,
    );
    assert_eq!(c.verdict, BoundVerdict::Inconclusive);
    assert!(
        c.message
            .contains("need at least 3 samples of each, have 2 and 3"),
        "{}",
        c.message
    );
    let d = check_absolute_bound(Measured::new("frame", &[20.0]), 10.0, 0.05, 0.95);
    assert_eq!(d.verdict, BoundVerdict::Inconclusive);
    assert!(d.message.contains("have 1"), "{}", d.message);
    assert!(!d.verdict.is_failure());
}

#[test]
fn wide_interval_is_inconclusive_not_failed() {
    // point ratio 1.2 but the interval spans the bound
    let b = [10.0, 5.0, 15.0, 10.0, 20.0];
    let a = [12.0, 4.0, 25.0, 12.0, 6.0];
    let c = check_relative_bound(
        Measured::new("a", &a),
        Measured::new("b", &b),
        1.0,
        0.05,
        0.95,
    );
    assert!(close(c.ratio, 1.2, 1e-12));
    assert_eq!(c.verdict, BoundVerdict::Inconclusive, "{}", c.message);
    assert!(c.message.contains("too noisy"), "{}", c.message);
}

#[test]
fn absolute_bound() {
    let a = noisy(12.0, 0.02, 12, 9);
    let c = check_absolute_bound(Measured::new("frame", &a), 10.0, 0.05, 0.95);
    assert_eq!(c.verdict, BoundVerdict::Exceeded, "{}", c.message);
    assert!(
        c.message.contains("> limit 10.00 ms (+5 % effect)"),
        "{}",
        c.message
    );
    let ok = check_absolute_bound(Measured::new("frame", &a), 16.0, 0.05, 0.95);
    assert_eq!(ok.verdict, BoundVerdict::Within, "{}", ok.message);
}

#[test]
fn compare_runs_one_and_several_bases() {
    let base = noisy(10.0, 0.02, 20, 11);
    let slower = noisy(12.0, 0.02, 20, 12);
    let d = compare_runs(&slower, &[&base], 0.05).unwrap();
    assert_eq!(d.moved, Moved::Slower);
    assert_eq!(d.between_run_noise, None);
    let faster = noisy(8.0, 0.02, 20, 13);
    assert_eq!(
        compare_runs(&faster, &[&base], 0.05).unwrap().moved,
        Moved::Faster
    );
    let same = noisy(10.0, 0.02, 20, 14);
    assert_eq!(
        compare_runs(&same, &[&base], 0.05).unwrap().moved,
        Moved::Unchanged
    );

    // Bases whose medians spread by ~10 % from run to run: a 12 % move in
    // a tight current run is within that noise once the interval widens.
    let bases: Vec<Vec<f64>> = [9.0, 10.0, 11.0]
        .iter()
        .enumerate()
        .map(|(i, &l)| noisy(l, 0.01, 20, 20 + i as u64))
        .collect();
    let refs: Vec<&[f64]> = bases.iter().map(Vec::as_slice).collect();
    let cur = noisy(11.2, 0.01, 20, 30);
    let one = compare_runs(&cur, &refs[1..2], 0.05).unwrap();
    assert_eq!(one.moved, Moved::Slower, "{one:?}");
    let many = compare_runs(&cur, &refs, 0.05).unwrap();
    let cv_b = many.between_run_noise.unwrap();
    assert!(close(cv_b, 0.1, 0.01), "{many:?}");
    assert_eq!(many.moved, Moved::Unchanged, "{many:?}");
    assert!(many.lo < one.lo && many.hi > one.hi);
    assert!(compare_runs(&[], &refs, 0.05).is_none());
    assert!(compare_runs(&cur, &[], 0.05).is_none());
}

#[test]
fn pooled_noise_weights_cases_by_their_degrees_of_freedom() {
    let e = std::f64::consts::E;
    // Case 1: logs 0, 0.2 (var 0.02, 1 dof); case 2: logs 0, 0, 0.3 (var
    // 0.03, 2 dof); pooled (0.02 + 0.06) / 3.
    let c1 = [1.0, e.powf(0.2)];
    let c2 = [1.0, 1.0, e.powf(0.3)];
    let p = PooledNoise::of([&c1[..], &c2[..], &[5.0][..], &[][..]]).unwrap();
    assert!(close(p.dof, 3.0, 1e-12));
    assert!(close(p.sd_log, (0.08f64 / 3.0).sqrt(), 1e-12), "{p:?}");
    assert_eq!(PooledNoise::of([&[1.0][..]]), None);
}

#[test]
fn student_t_quantile_values() {
    // Exact two-sided 95 % values: 3.182 (3 dof), 2.776 (4), 2.571 (5),
    // 2.228 (10), 2.042 (30).
    for (dof, exact) in [
        (3.0, 3.182),
        (4.0, 2.776),
        (5.0, 2.571),
        (10.0, 2.228),
        (30.0, 2.042),
    ] {
        let t = student_t_quantile(0.975, dof);
        assert!((t - exact).abs() < 0.0006, "{dof}: {t} vs {exact}");
    }
    assert!(close(
        student_t_quantile(0.975, f64::INFINITY),
        1.959_963_985,
        1e-8
    ));
}

#[test]
fn normal_quantile_values() {
    assert!(close(normal_quantile(0.975), 1.959_963_985, 1e-8));
    assert!(close(normal_quantile(0.5), 0.0, 1e-12));
    assert!(close(normal_quantile(0.01), -2.326_347_874, 1e-8));
}

#[test]
fn karp_flatt_of_the_seed_paper() {
    // 454.07 ms at 1 thread, 125.22 ms at 4: S = 454.07 / 125.22 = 3.6262
    let s = speedup(454.07, 125.22);
    assert!(close(s, 3.626_18, 1e-4), "{s}");
    // efficiency 3.6262 / 4 = 0.9065
    assert!(close(parallel_efficiency(454.07, 125.22, 4), 0.906_5, 1e-4));
    // e = (1/3.6262 - 1/4) / (1 - 1/4) = (0.27577 - 0.25) / 0.75 = 0.0344 ≈ 3 %
    let e = amdahl_serial_fraction(s, 4).unwrap();
    assert!(close(e, 0.034_36, 1e-4), "{e}");
    assert_eq!(amdahl_serial_fraction(s, 1), None);
    // linear speedup: no serial fraction
    assert!(close(amdahl_serial_fraction(8.0, 8).unwrap(), 0.0, 1e-12));
}

fn finite_sample() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.01f64..1000.0, 1..40)
}

proptest! {
    #[test]
    fn median_within_min_max(xs in finite_sample()) {
        let m = median(&xs).unwrap();
        prop_assert!(min(&xs).unwrap() <= m && m <= max(&xs).unwrap());
    }

    #[test]
    fn percentile_monotone(xs in finite_sample(), p in 0.0f64..100.0, q in 0.0f64..100.0) {
        let (lo, hi) = if p <= q { (p, q) } else { (q, p) };
        prop_assert!(percentile(&xs, lo).unwrap() <= percentile(&xs, hi).unwrap());
    }

    #[test]
    fn ratio_ci_contains_point(a in prop::collection::vec(0.01f64..1000.0, 3..30),
                               b in prop::collection::vec(0.01f64..1000.0, 3..30),
                               seed in any::<u64>()) {
        let r = ratio_ci(&a, &b, 0.95, 400, seed).unwrap();
        prop_assert!(r.lo <= r.ratio && r.ratio <= r.hi, "{:?}", r);
    }
}
