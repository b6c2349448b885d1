//! Manifest errors: which file, where in it, and what is wrong, displayed as
//! `path:line:column: problem` so that editors and CI logs link to the spot.

use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

/// A manifest could not be loaded. `vkgate` exits 2 on it.
#[derive(Debug, thiserror::Error)]
pub struct ManifestError {
    /// The manifest file, as the user named it.
    pub path: PathBuf,
    /// 1-based line and column of the offending text, where known.
    pub line: Option<usize>,
    pub column: Option<usize>,
    #[source]
    pub kind: ManifestErrorKind,
}

impl fmt::Display for ManifestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        write!(f, ": {}", self.kind)
    }
}

/// What is wrong with the manifest. Messages are lowercase fragments.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ManifestErrorKind {
    #[error("cannot read the manifest: {0}")]
    Read(#[source] std::io::Error),
    /// TOML syntax, unknown keys, wrong types and out-of-range values, with
    /// toml's message.
    #[error("{0}")]
    Toml(String),
    #[error("the suite has no fixtures: add a [[fixture]] table")]
    NoFixtures,
    #[error("invalid {what} name `{name}`: {why}")]
    BadName {
        what: &'static str,
        name: String,
        why: &'static str,
    },
    #[error("duplicate fixture name `{name}` (first defined on line {first_line})")]
    DuplicateFixture { name: String, first_line: usize },
    #[error(
        "duplicate view name `{name}` in fixture `{fixture}` (first defined on line {first_line})"
    )]
    DuplicateView {
        fixture: String,
        name: String,
        first_line: usize,
    },
    #[error("duplicate case name `{0}`")]
    DuplicateCase(String),
    #[error("the manifest expands to more than {limit} cases (fixture `{fixture}` alone adds {adds}): split it, narrow its axes, or raise --max-cases")]
    TooManyCases {
        limit: usize,
        fixture: String,
        adds: u64,
    },
    #[error("fixture {0} draws nothing: give one of `mesh`, `grid` or `fault`")]
    NoSource(String),
    #[error("fixture {0} gives both `mesh` and `grid`: a grid names its mesh inside `grid`")]
    MeshAndGrid(String),
    #[error("fixture `{0}`: a fault fixture cannot be a grid")]
    FaultGrid(String),
    #[error("mesh file `{given}` does not exist (looked for {resolved})")]
    MissingMesh { given: String, resolved: PathBuf },
    #[error("mesh file `{0}` has an unsupported format: expected .obj, .gltf or .glb")]
    MeshFormat(String),
    #[error(
        "fixture `{0}` has no comparison method: set `compare` in [defaults] or in the fixture"
    )]
    NoCompare(String),
    #[error("view `{0}` needs exactly one camera: `framed = {{ .. }}` or `look_at = {{ .. }}`")]
    Camera(String),
    /// Any other semantic check (grid sizes, camera values, bounds).
    #[error("{0}")]
    Invalid(String),
}

/// 1-based line and column (in characters) of a byte offset in `src`,
/// whose lines start at `line_starts` (byte offsets, ascending, from 0).
fn line_col(src: &str, line_starts: &[usize], offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    // A span may start inside a multi-byte character only if toml is wrong;
    // back off to a boundary rather than panic.
    let mut at = offset;
    while !src.is_char_boundary(at) {
        at -= 1;
    }
    // A binary search, not a scan from the start: every fixture records
    // its line, and a scan would make loading quadratic in the file's size.
    let line = line_starts.partition_point(|&s| s <= at).max(1);
    let line_start = line_starts[line - 1];
    let column = src[line_start..at].chars().count() + 1;
    (line, column)
}

/// Builds errors for one manifest, mapping spans to lines.
pub(super) struct ErrorSite<'a> {
    pub path: &'a std::path::Path,
    pub src: &'a str,
    line_starts: Vec<usize>,
}

impl<'a> ErrorSite<'a> {
    pub fn new(path: &'a std::path::Path, src: &'a str) -> ErrorSite<'a> {
        let line_starts = std::iter::once(0)
            .chain(src.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        ErrorSite {
            path,
            src,
            line_starts,
        }
    }

    pub fn at(&self, span: Option<Range<usize>>, kind: ManifestErrorKind) -> ManifestError {
        let (line, column) = match span {
            Some(s) => {
                let (l, c) = line_col(self.src, &self.line_starts, s.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        ManifestError {
            path: self.path.to_path_buf(),
            line,
            column,
            kind,
        }
    }

    pub fn line_of(&self, span: &Range<usize>) -> usize {
        line_col(self.src, &self.line_starts, span.start).0
    }
}
