//! The manifest as TOML says it, before defaults are applied and names are
//! checked. Every value that can be checked on its own (an MSAA level, a
//! resolution, a pass name, a non-empty axis list) is checked while
//! deserialising, so that toml attaches the value's span to the error and the
//! message points at the exact line and column.

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::HashSet;
use std::fmt;
use std::hash::Hash;
use std::time::Duration;
use toml::Spanned;

use super::model::{DeviceClass, FaultKind, Metric, Resolution, MAX_THREADS, MSAA_LEVELS};
use crate::gate::compare::Method;
use vkgate_renderer::PassKind;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawManifest {
    /// What the suite is for (shown in reports).
    pub description: Option<String>,
    #[serde(default)]
    pub defaults: RawDefaults,
    #[serde(default, rename = "fixture")]
    pub fixtures: Vec<Spanned<RawFixture>>,
    #[serde(default, rename = "bound")]
    pub bounds: Vec<Spanned<RawBound>>,
}

/// `ci/expectations/<device>/bounds.toml`: a device family's absolute
/// timing bounds.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDeviceBounds {
    #[serde(default, rename = "bound")]
    pub bounds: Vec<Spanned<RawBound>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDefaults {
    pub timeout: Option<HumanDuration>,
    pub threads: Option<Axis<Threads>>,
    pub msaa: Option<Axis<Msaa>>,
    pub passes: Option<Passes>,
    pub resolutions: Option<Axis<Resolution>>,
    pub compare: Option<Method>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFixture {
    pub name: Option<Spanned<String>>,
    pub mesh: Option<Spanned<String>>,
    pub grid: Option<Spanned<RawGrid>>,
    pub fault: Option<Spanned<FaultKind>>,
    pub timeout: Option<HumanDuration>,
    pub threads: Option<Axis<Threads>>,
    pub msaa: Option<Axis<Msaa>>,
    pub passes: Option<Passes>,
    pub resolutions: Option<Axis<Resolution>>,
    pub compare: Option<Method>,
    /// `full` (the default), `auto` or a fraction of the triangles.
    pub detail: Option<Spanned<String>>,
    #[serde(default, rename = "view")]
    pub views: Vec<Spanned<RawView>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGrid {
    pub mesh: Spanned<String>,
    pub columns: u32,
    pub rows: u32,
    pub draws_per_instance: Option<u32>,
    pub spacing: Option<f32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawView {
    pub name: Spanned<String>,
    pub framed: Option<RawFramed>,
    pub look_at: Option<RawLookAt>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFramed {
    #[serde(default)]
    pub yaw: f32,
    #[serde(default)]
    pub pitch: f32,
    pub fov: Option<f32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLookAt {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    pub up: Option<[f32; 3]>,
    pub fov: Option<f32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBound {
    pub metric: Metric,
    #[serde(default)]
    pub case: RawSelector,
    pub at_most: Spanned<BoundValue>,
    pub of: Option<RawSelector>,
    pub min_cores: Option<u32>,
    #[serde(default)]
    pub device_class: Vec<DeviceClass>,
    pub reason: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSelector {
    pub fixture: Option<String>,
    pub view: Option<String>,
    pub resolution: Option<Resolution>,
    pub threads: Option<Threads>,
    pub msaa: Option<Msaa>,
    pub pass: Option<PassKind>,
}

/// `at_most`: a number is a ratio (with `of`), a string a duration.
#[derive(Debug)]
pub(super) enum BoundValue {
    Ratio(f64),
    Duration(Duration),
}

impl<'de> Deserialize<'de> for BoundValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = BoundValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a ratio (number, with `of`) or a duration string such as \"4ms\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<BoundValue, E> {
                if v.is_finite() && v > 0.0 {
                    Ok(BoundValue::Ratio(v))
                } else {
                    Err(E::custom(format!(
                        "ratio must be a positive number, got {v}"
                    )))
                }
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<BoundValue, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<BoundValue, E> {
                self.visit_f64(v as f64)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<BoundValue, E> {
                parse_duration(v)
                    .map(BoundValue::Duration)
                    .map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

/// Why a duration was refused.
#[derive(Debug, thiserror::Error)]
pub enum DurationError {
    #[error("invalid duration `{text}`: {source} (write e.g. \"60s\" or \"250ms\")")]
    Unreadable {
        text: String,
        #[source]
        source: humantime::DurationError,
    },
    #[error("invalid duration `{0}`: must be greater than zero")]
    Zero(String),
}

/// A duration as manifests and `--timeout` take it: humantime, above zero.
pub fn parse_duration(s: &str) -> Result<Duration, DurationError> {
    let d = humantime::parse_duration(s).map_err(|source| DurationError::Unreadable {
        text: s.to_owned(),
        source,
    })?;
    if d.is_zero() {
        return Err(DurationError::Zero(s.to_owned()));
    }
    Ok(d)
}

/// A humantime duration string (`"60s"`, `"1m 30s"`), greater than zero.
#[derive(Clone, Copy, Debug)]
pub(super) struct HumanDuration(pub Duration);

impl<'de> Deserialize<'de> for HumanDuration {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        parse_duration(&s)
            .map(HumanDuration)
            .map_err(de::Error::custom)
    }
}

/// A value of one axis, with the axis's name for messages.
pub(super) trait AxisValue: Sized + PartialEq + Eq + Hash + fmt::Display {
    const AXIS: &'static str;
}

impl AxisValue for Threads {
    const AXIS: &'static str = "threads";
}
impl AxisValue for Msaa {
    const AXIS: &'static str = "msaa";
}
impl AxisValue for Resolution {
    const AXIS: &'static str = "resolutions";
}
impl AxisValue for PassKind {
    const AXIS: &'static str = "passes";
}

/// A non-empty list of distinct axis values. Empty lists and duplicates are
/// rejected: an empty axis would silently drop a fixture, a duplicate would
/// give two cases one name.
#[derive(Clone, Debug)]
pub(super) struct Axis<T>(pub Vec<T>);

fn check_axis<T: AxisValue, E: de::Error>(values: Vec<T>) -> Result<Vec<T>, E> {
    if values.is_empty() {
        return Err(E::custom(format!(
            "`{}` must list at least one value",
            T::AXIS
        )));
    }
    let mut seen = HashSet::new();
    for v in &values {
        if !seen.insert(v) {
            return Err(E::custom(format!(
                "`{}` lists `{v}` twice (each value gives its own cases)",
                T::AXIS
            )));
        }
    }
    Ok(values)
}

impl<'de, T: AxisValue + Deserialize<'de>> Deserialize<'de> for Axis<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<T>::deserialize(d)?;
        check_axis(v).map(Axis)
    }
}

/// `passes`: a list of pass names, or `"all"` for every configuration in
/// The README's order.
#[derive(Clone, Debug)]
pub(super) struct Passes(pub Vec<PassKind>);

impl<'de> Deserialize<'de> for Passes {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Passes;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of pass configuration names, or \"all\"")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Passes, E> {
                if v == "all" {
                    Ok(Passes(PassKind::ALL.to_vec()))
                } else {
                    Err(E::custom(format!(
                        "`passes` must be a list of names or \"all\", got \"{v}\""
                    )))
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Passes, A::Error> {
                let mut out = Vec::new();
                while let Some(p) = seq.next_element::<PassKind>()? {
                    out.push(p);
                }
                check_axis(out).map(Passes)
            }
        }
        d.deserialize_any(V)
    }
}

/// A worker-thread count, 1..=MAX_THREADS.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) struct Threads(pub u32);

impl fmt::Display for Threads {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<'de> Deserialize<'de> for Threads {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let n = i64::deserialize(d)?;
        if (1..=i64::from(MAX_THREADS)).contains(&n) {
            Ok(Threads(n as u32))
        } else {
            Err(de::Error::custom(format!(
                "thread count must be between 1 and {MAX_THREADS}, got {n}"
            )))
        }
    }
}

/// An MSAA sample count: 1, 2, 4 or 8.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) struct Msaa(pub u32);

impl fmt::Display for Msaa {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<'de> Deserialize<'de> for Msaa {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let n = i64::deserialize(d)?;
        match MSAA_LEVELS.iter().find(|&&m| i64::from(m) == n) {
            Some(&m) => Ok(Msaa(m)),
            None => Err(de::Error::custom(format!(
                "MSAA sample count must be 1, 2, 4 or 8, got {n}"
            ))),
        }
    }
}
