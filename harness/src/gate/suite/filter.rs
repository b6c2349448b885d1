//! Case selection as `cargo test` users expect it, and sharding.
//!
//! Filters: a case runs if it matches any positional filter (all cases run
//! when there is none) and no `--skip` filter. A filter is a substring of the
//! name; with `--exact`, the whole name. A filter written `re:PATTERN` is a
//! regular expression instead (`regex` syntax): it may match anywhere in the
//! name, or, with `--exact`, must match the whole name. `--exact` applies to
//! skips as it does in libtest.
//!
//! Shards: `--shard I/N` (1-based) keeps the cases whose name hashes to
//! shard I (FNV-1a 64 of the name, modulo N). The hash depends on the name
//! alone, so a case stays in its shard when cases are added, removed or
//! filtered out — a shard's history stays comparable between runs, and
//! `list` and `run` agree whatever the filters. The price is balance: shard
//! sizes vary by a few percent on large suites. `--shard count:I/N` deals the
//! filtered list round-robin instead (perfect balance, assignment shifts
//! when the list changes); `hash:I/N` names the default explicitly.

use regex::Regex;
use std::fmt;
use std::str::FromStr;

/// A regular expression filter had a syntax error.
#[derive(Debug, thiserror::Error)]
#[error("invalid regular expression in filter `{filter}`: {source}")]
pub struct FilterError {
    pub filter: String,
    #[source]
    pub source: regex::Error,
}

#[derive(Clone, Debug)]
enum Pattern {
    Text(String),
    Regex(Regex),
}

impl Pattern {
    fn new(filter: &str, exact: bool) -> Result<Pattern, FilterError> {
        match filter.strip_prefix("re:") {
            Some(re) => {
                let src = if exact {
                    format!("^(?:{re})$")
                } else {
                    re.to_string()
                };
                Regex::new(&src)
                    .map(Pattern::Regex)
                    .map_err(|source| FilterError {
                        filter: filter.to_string(),
                        source,
                    })
            }
            None => Ok(Pattern::Text(filter.to_string())),
        }
    }

    fn matches(&self, name: &str, exact: bool) -> bool {
        match self {
            Pattern::Text(t) if exact => name == t,
            Pattern::Text(t) => name.contains(t.as_str()),
            Pattern::Regex(r) => r.is_match(name),
        }
    }
}

/// Positional filters, skips and `--exact`.
#[derive(Clone, Debug, Default)]
pub struct Filter {
    include: Vec<Pattern>,
    skip: Vec<Pattern>,
    exact: bool,
}

impl Filter {
    /// Every case.
    pub fn all() -> Filter {
        Filter::default()
    }

    pub fn new<S: AsRef<str>>(
        filters: &[S],
        skips: &[S],
        exact: bool,
    ) -> Result<Filter, FilterError> {
        let compile = |list: &[S]| {
            list.iter()
                .map(|f| Pattern::new(f.as_ref(), exact))
                .collect::<Result<Vec<_>, _>>()
        };
        Ok(Filter {
            include: compile(filters)?,
            skip: compile(skips)?,
            exact,
        })
    }

    pub fn matches(&self, name: &str) -> bool {
        (self.include.is_empty() || self.include.iter().any(|p| p.matches(name, self.exact)))
            && !self.skip.iter().any(|p| p.matches(name, self.exact))
    }
}

/// How a shard picks its cases (see the module docs for the trade-off).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardMode {
    /// By a stable hash of the case name (the default).
    Hash,
    /// Round-robin over the filtered list.
    Count,
}

/// `--shard I/N`: shard `index` (1-based) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
    pub mode: ShardMode,
}

/// A `--shard` argument that does not parse.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("invalid shard `{given}`: {why}")]
pub struct ShardError {
    pub given: String,
    pub why: String,
}

impl FromStr for Shard {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Shard, ShardError> {
        let err = |why: &str| ShardError {
            given: s.to_string(),
            why: why.to_string(),
        };
        let (mode, rest) = if let Some(r) = s.strip_prefix("count:") {
            (ShardMode::Count, r)
        } else if let Some(r) = s.strip_prefix("hash:") {
            (ShardMode::Hash, r)
        } else {
            (ShardMode::Hash, s)
        };
        let (i, n) = rest
            .split_once('/')
            .ok_or_else(|| err("expected I/N, e.g. 2/4 (shard 2 of 4)"))?;
        let num = |v: &str, what: &str| -> Result<u32, ShardError> {
            if v.is_empty() || !v.bytes().all(|b| b.is_ascii_digit()) {
                return Err(err(&format!("{what} `{v}` is not a positive whole number")));
            }
            v.parse()
                .map_err(|_| err(&format!("{what} `{v}` is too large")))
        };
        let index = num(i, "shard index")?;
        let count = num(n, "shard count")?;
        if count == 0 {
            return Err(err("the shard count must be at least 1"));
        }
        if index == 0 || index > count {
            return Err(err(&format!(
                "the shard index must be between 1 and {count} (shards are numbered from 1)"
            )));
        }
        Ok(Shard { index, count, mode })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.mode {
            ShardMode::Hash => write!(f, "{}/{}", self.index, self.count),
            ShardMode::Count => write!(f, "count:{}/{}", self.index, self.count),
        }
    }
}

/// FNV-1a, 64-bit: tiny, and unlike `DefaultHasher` fixed forever, so shard
/// assignment never changes with the Rust version.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Shard {
    /// Which shard (1-based) a name falls in, by hash.
    pub fn hash_shard_of(name: &str, count: u32) -> u32 {
        (fnv1a(name.as_bytes()) % u64::from(count.max(1))) as u32 + 1
    }

    /// This shard's part of an (already filtered) list, in list order.
    pub fn select<T>(&self, items: Vec<T>, name: impl Fn(&T) -> &str) -> Vec<T> {
        match self.mode {
            ShardMode::Hash => items
                .into_iter()
                .filter(|it| Self::hash_shard_of(name(it), self.count) == self.index)
                .collect(),
            ShardMode::Count => items
                .into_iter()
                .enumerate()
                .filter(|(i, _)| (*i as u64 % u64::from(self.count)) + 1 == u64::from(self.index))
                .map(|(_, it)| it)
                .collect(),
        }
    }
}
