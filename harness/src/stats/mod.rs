//! Timing statistics and the decisions made on them.
//!
//! A timing bound in a suite manifest (`record(threads=4) <= 0.35 *
//! record(threads=1)`, `frame <= 12 ms`) must not turn scheduler noise into
//! a red CI job. So a bound fails only when it is exceeded *beyond the
//! measured noise* (the lower end of a bootstrap confidence interval is past
//! the bound) *and* by more than a minimum effect size (a 0.5 % excess that
//! happens to be significant is not worth a failure). Medians, not means, are
//! compared, because timing distributions have long right tails.
//!
//! Everything here is pure and deterministic: the bootstrap draws from a
//! fixed-seed [`SplitMix64`], so the same samples give the same verdict on
//! every machine and every rerun of `vkgate report`.
//!
//! NaN handling: the functions assume NaN-free input but never panic on it;
//! NaNs are dropped before anything is computed (a sample of only NaNs is
//! empty, hence `None`). Infinities are kept and ordered as usual.

use std::fmt;

/// The confidence of the intervals when a caller states none.
pub const DEFAULT_CONFIDENCE: f64 = 0.95;
/// Bootstrap resamples when a caller states none: enough for a stable 95 %
/// percentile interval, cheap for the few dozen samples a case records.
pub const DEFAULT_RESAMPLES: usize = 2000;
/// The bootstrap seed when a caller states none.
pub const DEFAULT_SEED: u64 = 0x5EED_0F76_4A7E;
/// Fewer samples than this and a decision is [`BoundVerdict::Inconclusive`]:
/// a median of one or two values says nothing about noise.
pub const MIN_SAMPLES: usize = 3;

/// The samples without NaNs, sorted ascending.
fn sorted(xs: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| !x.is_nan()).collect();
    v.sort_by(f64::total_cmp);
    v
}

/// Percentile `p` (0–100) of an already sorted, NaN-free, non-empty slice,
/// by linear interpolation between closest ranks.
fn percentile_sorted(v: &[f64], p: f64) -> f64 {
    let p = p.clamp(0.0, 100.0);
    let rank = p / 100.0 * (v.len() - 1) as f64;
    let lo = rank.floor() as usize;
    let hi = rank.ceil() as usize;
    let (a, b) = (v[lo], v[hi]);
    if lo == hi || a == b {
        // Also keeps equal infinities from giving inf - inf = NaN.
        a
    } else {
        a + (b - a) * (rank - lo as f64)
    }
}

/// Percentile `p` (0–100, clamped) by linear interpolation between closest
/// ranks: rank `p/100 * (n-1)` of the sorted samples, interpolated between
/// its two neighbours. This is numpy's default (`method="linear"`) and
/// Excel's `PERCENTILE.INC`, so figures can be checked by hand or in numpy.
/// `None` for an empty sample or a NaN `p`.
pub fn percentile(xs: &[f64], p: f64) -> Option<f64> {
    let v = sorted(xs);
    if v.is_empty() || p.is_nan() {
        return None;
    }
    Some(percentile_sorted(&v, p))
}

/// The median (percentile 50: the mean of the middle two for even `n`).
pub fn median(xs: &[f64]) -> Option<f64> {
    percentile(xs, 50.0)
}

/// The 95th percentile: the tail a frame-time budget cares about.
pub fn p95(xs: &[f64]) -> Option<f64> {
    percentile(xs, 95.0)
}

/// The smallest sample.
pub fn min(xs: &[f64]) -> Option<f64> {
    sorted(xs).first().copied()
}

/// The largest sample.
pub fn max(xs: &[f64]) -> Option<f64> {
    sorted(xs).last().copied()
}

/// The arithmetic mean.
pub fn mean(xs: &[f64]) -> Option<f64> {
    let v = sorted(xs);
    if v.is_empty() {
        None
    } else {
        Some(v.iter().sum::<f64>() / v.len() as f64)
    }
}

/// The sample standard deviation (divisor `n - 1`); `None` below 2 samples.
pub fn stddev(xs: &[f64]) -> Option<f64> {
    let v = sorted(xs);
    if v.len() < 2 {
        return None;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let ss: f64 = v.iter().map(|x| (x - m) * (x - m)).sum();
    Some((ss / (v.len() - 1) as f64).sqrt())
}

/// The coefficient of variation, `stddev / mean`: noise relative to the
/// level, comparable between a 0.1 ms and a 100 ms metric. `None` below 2
/// samples or for a zero mean.
pub fn cv(xs: &[f64]) -> Option<f64> {
    let m = mean(xs)?;
    let s = stddev(xs)?;
    if m == 0.0 {
        None
    } else {
        Some(s / m)
    }
}

/// What the report prints of one metric.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// Samples used (NaNs dropped).
    pub n: usize,
    pub median: f64,
    pub p95: f64,
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    /// `None` for a single sample (no spread to measure) or a zero mean.
    pub cv: Option<f64>,
}

impl Summary {
    /// The summary of a sample; `None` when it is empty (after NaNs go).
    pub fn of(xs: &[f64]) -> Option<Summary> {
        let v = sorted(xs);
        if v.is_empty() {
            return None;
        }
        Some(Summary {
            n: v.len(),
            median: percentile_sorted(&v, 50.0),
            p95: percentile_sorted(&v, 95.0),
            min: v[0],
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
            cv: cv(&v),
        })
    }
}

/// splitmix64 (Steele, Lea & Flood 2014): a tiny, well-mixed 64-bit
/// generator. Not cryptographic, which a bootstrap does not need; chosen so
/// that the harness takes no dependency for it and the stream is fixed by
/// the seed alone.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// An index in `0..n` by multiply-shift (Lemire); the bias, below
    /// `n / 2^64`, is immaterial here. `n` must be non-zero.
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }

    /// A float uniform in `[0, 1)`, from the top 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The median of a resample with replacement of `v`, using `buf` as scratch.
fn resample_median(v: &[f64], rng: &mut SplitMix64, buf: &mut Vec<f64>) -> f64 {
    buf.clear();
    buf.extend((0..v.len()).map(|_| v[rng.below(v.len())]));
    buf.sort_by(f64::total_cmp);
    percentile_sorted(buf, 50.0)
}

/// The two-sided percentile interval of a bootstrap distribution.
fn interval(mut dist: Vec<f64>, confidence: f64) -> (f64, f64) {
    dist.retain(|x| !x.is_nan());
    dist.sort_by(f64::total_cmp);
    let c = if confidence.is_nan() {
        DEFAULT_CONFIDENCE
    } else {
        confidence.clamp(0.0, 1.0)
    };
    let tail = (1.0 - c) / 2.0 * 100.0;
    (
        percentile_sorted(&dist, tail),
        percentile_sorted(&dist, 100.0 - tail),
    )
}

/// A percentile-bootstrap confidence interval of the median: `resamples`
/// resamples with replacement, the `(1-c)/2` and `(1+c)/2` percentiles of
/// their medians. Deterministic for a given `seed`. `None` for an empty
/// sample; `resamples == 0` is taken as 1.
pub fn bootstrap_median_ci(
    samples: &[f64],
    confidence: f64,
    resamples: usize,
    seed: u64,
) -> Option<(f64, f64)> {
    let v = sorted(samples);
    if v.is_empty() {
        return None;
    }
    let mut rng = SplitMix64::new(seed);
    let mut buf = Vec::with_capacity(v.len());
    let dist = (0..resamples.max(1))
        .map(|_| resample_median(&v, &mut rng, &mut buf))
        .collect();
    Some(interval(dist, confidence))
}

/// `median(a) / median(b)` with a bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RatioEstimate {
    pub ratio: f64,
    pub lo: f64,
    pub hi: f64,
}

/// `median(a) / median(b)` and its percentile-bootstrap interval, `a` and `b`
/// resampled independently (they are separate measurements, not pairs).
/// `None` when either sample is empty or `median(b)` is zero; a resample
/// whose `b` median is zero gives an infinite ratio, which only widens `hi`.
pub fn ratio_ci(
    a: &[f64],
    b: &[f64],
    confidence: f64,
    resamples: usize,
    seed: u64,
) -> Option<RatioEstimate> {
    let (va, vb) = (sorted(a), sorted(b));
    if va.is_empty() || vb.is_empty() {
        return None;
    }
    let mb = percentile_sorted(&vb, 50.0);
    if mb == 0.0 {
        return None;
    }
    let ratio = percentile_sorted(&va, 50.0) / mb;
    let mut rng = SplitMix64::new(seed);
    let mut buf = Vec::with_capacity(va.len().max(vb.len()));
    let dist = (0..resamples.max(1))
        .map(|_| {
            let ma = resample_median(&va, &mut rng, &mut buf);
            ma / resample_median(&vb, &mut rng, &mut buf)
        })
        .collect();
    let (lo, hi) = interval(dist, confidence);
    Some(RatioEstimate { ratio, lo, hi })
}

/// One metric's samples with the name the messages print.
#[derive(Clone, Copy, Debug)]
pub struct Measured<'a> {
    /// e.g. `record(threads=4)`.
    pub label: &'a str,
    /// Times in milliseconds (lower is better).
    pub samples_ms: &'a [f64],
}

impl<'a> Measured<'a> {
    pub fn new(label: &'a str, samples_ms: &'a [f64]) -> Self {
        Measured { label, samples_ms }
    }
}

/// The outcome of a timing bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundVerdict {
    /// Not exceeded, or exceeded by less than the minimum effect size.
    Within,
    /// Exceeded beyond the noise and by more than the minimum effect: fail.
    Exceeded,
    /// The point estimate is past the bound by more than the minimum effect
    /// but the interval reaches back to it (too noisy to fail), or there are
    /// fewer than [`MIN_SAMPLES`] samples. Never a failure; the report
    /// flags it.
    Inconclusive,
}

impl BoundVerdict {
    /// Whether the case fails on this bound.
    pub fn is_failure(self) -> bool {
        self == BoundVerdict::Exceeded
    }
}

impl fmt::Display for BoundVerdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            BoundVerdict::Within => "within",
            BoundVerdict::Exceeded => "exceeded",
            BoundVerdict::Inconclusive => "inconclusive",
        })
    }
}

/// A bound's decision with what it was made on.
///
/// `ratio`, `lo`, `hi` and `bound` share one scale: for a relative bound the
/// ratio `median(A)/median(B)` against `k`; for an absolute bound
/// `median(A)/limit` against 1 (the medians in ms are `median_a`,
/// `median_b`). For an inconclusive check on too few samples the figures
/// are NaN where they cannot be computed.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundCheck {
    pub verdict: BoundVerdict,
    pub ratio: f64,
    pub lo: f64,
    pub hi: f64,
    pub bound: f64,
    pub median_a: f64,
    /// `None` for an absolute bound.
    pub median_b: Option<f64>,
    /// One line for the report and the JUnit failure text.
    pub message: String,
}

/// `5` for 0.05, `2.5` for 0.025: the effect size as the message prints it.
fn pct(x: f64) -> String {
    let p = x * 100.0;
    if (p - p.round()).abs() < 1e-9 {
        format!("{p:.0}")
    } else {
        format!("{p:.1}")
    }
}

/// The verdict rule shared by both bounds: exceeded iff the interval's lower
/// end is past the bound AND the point estimate is past it by more than the
/// minimum effect.
fn decide(ratio: f64, lo: f64, bound: f64, min_effect: f64) -> BoundVerdict {
    let effect = bound * (1.0 + min_effect.max(0.0));
    if ratio <= effect {
        BoundVerdict::Within
    } else if lo > bound {
        BoundVerdict::Exceeded
    } else {
        BoundVerdict::Inconclusive
    }
}

fn relation(verdict: BoundVerdict, ratio: f64, bound: f64) -> &'static str {
    match verdict {
        BoundVerdict::Exceeded => ">",
        BoundVerdict::Inconclusive => "> (interval reaches the bound: too noisy to fail)",
        BoundVerdict::Within if ratio <= bound => "<=",
        BoundVerdict::Within => "> (by less than the minimum effect: within)",
    }
}

/// Checks `metric(A) <= k * metric(B)` on medians, with the default
/// resamples and seed. See the module docs for why it needs both the
/// interval and the effect size to fail.
///
/// Message, e.g.: `record(threads=4) = 3.10 ms vs record(threads=1) = 7.90
/// ms: ratio 0.392 [0.371, 0.415] > bound 0.35 (+5 % effect)`.
pub fn check_relative_bound(
    a: Measured<'_>,
    b: Measured<'_>,
    k: f64,
    min_effect: f64,
    confidence: f64,
) -> BoundCheck {
    let (na, nb) = (sorted(a.samples_ms).len(), sorted(b.samples_ms).len());
    let median_a = median(a.samples_ms).unwrap_or(f64::NAN);
    let median_b = median(b.samples_ms);
    let inconclusive = |why: String| BoundCheck {
        verdict: BoundVerdict::Inconclusive,
        ratio: median_b.map_or(f64::NAN, |mb| median_a / mb),
        lo: f64::NAN,
        hi: f64::NAN,
        bound: k,
        median_a,
        median_b,
        message: format!("{} vs {}: {why}", a.label, b.label),
    };
    if na < MIN_SAMPLES || nb < MIN_SAMPLES {
        return inconclusive(format!(
            "inconclusive: need at least {MIN_SAMPLES} samples of each, have {na} and {nb}"
        ));
    }
    let Some(est) = ratio_ci(
        a.samples_ms,
        b.samples_ms,
        confidence,
        DEFAULT_RESAMPLES,
        DEFAULT_SEED,
    ) else {
        return inconclusive(format!("inconclusive: median of {} is zero", b.label));
    };
    let verdict = decide(est.ratio, est.lo, k, min_effect);
    let message = format!(
        "{} = {:.2} ms vs {} = {:.2} ms: ratio {:.3} [{:.3}, {:.3}] {} bound {} (+{} % effect)",
        a.label,
        median_a,
        b.label,
        median_b.unwrap_or(f64::NAN),
        est.ratio,
        est.lo,
        est.hi,
        relation(verdict, est.ratio, k),
        k,
        pct(min_effect),
    );
    BoundCheck {
        verdict,
        ratio: est.ratio,
        lo: est.lo,
        hi: est.hi,
        bound: k,
        median_a,
        median_b,
        message,
    }
}

/// Checks `metric(A) <= limit_ms` on the median and its bootstrap
/// interval, by the same rule as [`check_relative_bound`]. The figures are
/// reported on the scale `median/limit` against 1.
///
/// Message, e.g.: `frame = 12.40 ms [12.10, 12.80] > limit 10.00 ms (+5 %
/// effect)`.
pub fn check_absolute_bound(
    a: Measured<'_>,
    limit_ms: f64,
    min_effect: f64,
    confidence: f64,
) -> BoundCheck {
    let n = sorted(a.samples_ms).len();
    let median_a = median(a.samples_ms).unwrap_or(f64::NAN);
    if n < MIN_SAMPLES || limit_ms.is_nan() || limit_ms <= 0.0 {
        let why = if n < MIN_SAMPLES {
            format!("need at least {MIN_SAMPLES} samples, have {n}")
        } else {
            format!("limit {limit_ms} ms is not positive")
        };
        return BoundCheck {
            verdict: BoundVerdict::Inconclusive,
            ratio: median_a / limit_ms,
            lo: f64::NAN,
            hi: f64::NAN,
            bound: 1.0,
            median_a,
            median_b: None,
            message: format!("{}: inconclusive: {why}", a.label),
        };
    }
    // n >= MIN_SAMPLES, so the interval exists.
    let (lo_ms, hi_ms) =
        bootstrap_median_ci(a.samples_ms, confidence, DEFAULT_RESAMPLES, DEFAULT_SEED)
            .unwrap_or((f64::NAN, f64::NAN));
    let (ratio, lo, hi) = (median_a / limit_ms, lo_ms / limit_ms, hi_ms / limit_ms);
    let verdict = decide(ratio, lo, 1.0, min_effect);
    let message = format!(
        "{} = {:.2} ms [{:.2}, {:.2}] {} limit {:.2} ms (+{} % effect)",
        a.label,
        median_a,
        lo_ms,
        hi_ms,
        relation(verdict, ratio, 1.0),
        limit_ms,
        pct(min_effect),
    );
    BoundCheck {
        verdict,
        ratio,
        lo,
        hi,
        bound: 1.0,
        median_a,
        median_b: None,
        message,
    }
}

/// Which way a metric moved between runs (times: lower is faster).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Moved {
    Faster,
    Slower,
    Unchanged,
}

impl fmt::Display for Moved {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Moved::Faster => "faster",
            Moved::Slower => "slower",
            Moved::Unchanged => "unchanged",
        })
    }
}

/// A metric of the current run against one or more base runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunDelta {
    /// `median(current) / base`, where base is the median of the base runs'
    /// medians (with one base run, its median).
    pub ratio: f64,
    pub lo: f64,
    pub hi: f64,
    pub moved: Moved,
    /// The coefficient of variation of the base runs' medians, when there
    /// are at least two base runs: how much a rerun moves by itself.
    pub between_run_noise: Option<f64>,
    /// The half-width, in log space, that the run-to-run noise adds to the
    /// interval (`exp` of it minus 1 is the smallest change it lets through).
    pub noise_half_width: Option<f64>,
}

/// Run-to-run noise measured over many cases of the same runs: the standard
/// deviation of log medians, pooled, and its degrees of freedom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PooledNoise {
    pub sd_log: f64,
    pub dof: f64,
}

impl PooledNoise {
    /// Pools the spread of each case's base-run medians (cases with fewer
    /// than 2 positive medians are left out): `sum(dof_i * var_i) / sum(dof_i)`.
    pub fn of<'a>(cases: impl IntoIterator<Item = &'a [f64]>) -> Option<PooledNoise> {
        let (mut ss, mut dof) = (0.0, 0.0);
        for medians in cases {
            let logs: Vec<f64> = medians
                .iter()
                .filter(|m| **m > 0.0)
                .map(|m| m.ln())
                .collect();
            if logs.len() < 2 {
                continue;
            }
            let mean = logs.iter().sum::<f64>() / logs.len() as f64;
            ss += logs.iter().map(|l| (l - mean).powi(2)).sum::<f64>();
            dof += (logs.len() - 1) as f64;
        }
        (dof > 0.0).then(|| PooledNoise {
            sd_log: (ss / dof).sqrt(),
            dof,
        })
    }
}

/// The `p` quantile of Student's t with `dof` degrees of freedom (statrs);
/// infinite dof is the normal quantile.
fn student_t_quantile(p: f64, dof: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if !dof.is_finite() {
        return normal_quantile(p);
    }
    match StudentsT::new(0.0, 1.0, dof.max(1.0)) {
        Ok(t) => t.inverse_cdf(p.clamp(1e-12, 1.0 - 1e-12)),
        Err(_) => normal_quantile(p),
    }
}

/// The standard normal quantile (statrs), for turning a confidence into a
/// z factor.
fn normal_quantile(p: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    Normal::standard().inverse_cdf(p.clamp(1e-12, 1.0 - 1e-12))
}

/// Compares a metric of the current run with the same metric of base runs,
/// for `vkgate report DIR BASE…` (default confidence and seed).
///
/// Method:
/// 1. The point ratio is `median(current) / m`, `m` the median of the base
///    runs' medians (robust to one odd base run).
/// 2. The within-run interval is a percentile bootstrap: each resample
///    resamples `current` and every base run independently and recomputes
///    the ratio the same way.
/// 3. With two or more base runs, the between-run noise `cv_b` is the CV of
///    their medians. A run's median also moves from run to run by this much
///    (thermal state, clocks, other tenants), which no within-run bootstrap
///    can see. The interval is widened in log space: each half-width `w`
///    becomes `sqrt(w² + (t·cv_b·sqrt(1 + 1/m))²)`, `t` Student's quantile
///    of the confidence with `m - 1` degrees of freedom and `m` the number
///    of base runs (the current run
///    is one draw; the base is an average of `m`). This counts within-run
///    noise twice (it is part of `cv_b` too), which errs towards
///    `Unchanged`: the right side for a gate.
/// 4. `Slower` iff `lo > 1` and `ratio > 1 + min_effect`; `Faster` iff
///    `hi < 1` and `ratio < 1 - min_effect`; otherwise `Unchanged`.
///
/// `None` when `current` is empty, no base run has samples, or the base
/// median is zero. Base runs without samples are ignored.
pub fn compare_runs(current: &[f64], bases: &[&[f64]], min_effect: f64) -> Option<RunDelta> {
    compare_runs_pooled(current, bases, min_effect, None, DEFAULT_CONFIDENCE)
}

/// [`compare_runs`], with the run-to-run noise also measured over the other
/// cases of the same runs (`pooled`). The noise used is the larger of the
/// case's own spread and the pooled one, with the pooled degrees of
/// freedom: many cases estimate the spread far better than one case's few
/// runs (a smaller t factor), and a case noisier than the rest still gets
/// its own, larger spread. The interval is two-sided at `confidence`
/// (a report of many metrics sets it from their number).
pub fn compare_runs_pooled(
    current: &[f64],
    bases: &[&[f64]],
    min_effect: f64,
    pooled: Option<PooledNoise>,
    confidence: f64,
) -> Option<RunDelta> {
    let cur = sorted(current);
    let bases: Vec<Vec<f64>> = bases
        .iter()
        .map(|b| sorted(b))
        .filter(|b| !b.is_empty())
        .collect();
    if cur.is_empty() || bases.is_empty() {
        return None;
    }
    let base_medians: Vec<f64> = bases.iter().map(|b| percentile_sorted(b, 50.0)).collect();
    let base = median(&base_medians)?;
    if base == 0.0 {
        return None;
    }
    let ratio = percentile_sorted(&cur, 50.0) / base;

    let mut rng = SplitMix64::new(DEFAULT_SEED);
    let mut buf = Vec::new();
    let mut meds = Vec::with_capacity(bases.len());
    let dist = (0..DEFAULT_RESAMPLES)
        .map(|_| {
            let c = resample_median(&cur, &mut rng, &mut buf);
            meds.clear();
            for b in &bases {
                meds.push(resample_median(b, &mut rng, &mut buf));
            }
            meds.sort_by(f64::total_cmp);
            c / percentile_sorted(&meds, 50.0)
        })
        .collect();
    let (mut lo, mut hi) = interval(dist, confidence);

    let between_run_noise = if base_medians.len() >= 2 {
        cv(&base_medians)
    } else {
        None
    };
    let mut noise_half_width = None;
    if let Some(cv_b) = between_run_noise {
        if ratio > 0.0 && lo > 0.0 && hi.is_finite() {
            // The spread is estimated from few medians: Student's t, not the
            // normal quantile, bounds the next run's median (a prediction
            // interval), with m - 1 degrees of freedom for one case alone.
            let m = base_medians.len() as f64;
            let (sd, dof) = match pooled {
                Some(p) => (p.sd_log.max(cv_b.abs()), p.dof.max(m - 1.0)),
                None => (cv_b.abs(), m - 1.0),
            };
            let z = student_t_quantile(0.5 + confidence / 2.0, dof);
            let b = z * sd * (1.0 + 1.0 / m).sqrt();
            noise_half_width = Some(b);
            let w_lo = (ratio / lo).ln().max(0.0);
            let w_hi = (hi / ratio).ln().max(0.0);
            lo = ratio * (-(w_lo * w_lo + b * b).sqrt()).exp();
            hi = ratio * (w_hi * w_hi + b * b).sqrt().exp();
        }
    }

    let e = min_effect.max(0.0);
    let moved = if lo > 1.0 && ratio > 1.0 + e {
        Moved::Slower
    } else if hi < 1.0 && ratio < 1.0 - e {
        Moved::Faster
    } else {
        Moved::Unchanged
    };
    Some(RunDelta {
        ratio,
        lo,
        hi,
        moved,
        between_run_noise,
        noise_half_width,
    })
}

/// Speedup of `n` threads over one: `t1 / tn`.
pub fn speedup(t1: f64, tn: f64) -> f64 {
    t1 / tn
}

/// Parallel efficiency: `t1 / (n · tn)`, the speedup per thread (1 = linear).
pub fn parallel_efficiency(t1: f64, tn: f64, n: u32) -> f64 {
    t1 / (f64::from(n) * tn)
}

/// The Karp–Flatt metric, the experimentally determined serial fraction:
/// `e = (1/S − 1/n) / (1 − 1/n)`. Unlike reading Amdahl's law backwards
/// from one point, it shows whether efficiency is lost to serial work (e
/// constant over n) or to overhead that grows with n (e rising). `None` for
/// `n < 2`, where it is undefined.
pub fn amdahl_serial_fraction(speedup: f64, n: u32) -> Option<f64> {
    if n < 2 {
        return None;
    }
    let inv_n = 1.0 / f64::from(n);
    Some((1.0 / speedup - inv_n) / (1.0 - inv_n))
}

#[cfg(test)]
mod tests;
