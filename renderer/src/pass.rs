//! Render-pass configurations (names are part of the product contract).

use std::fmt;
use std::str::FromStr;

/// One render-pass configuration of the README's table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PassKind {
    /// CLEAR/STORE colour and depth, `vkCmdResolveImage` after the pass.
    Baseline,
    /// Colour cleared by `vkCmdClearColorImage` outside the pass, then LOADed.
    Load,
    /// The mobile best practice: CLEAR/DONT_CARE MSAA, resolve in the subpass,
    /// transient (lazily allocated where offered) MSAA and depth.
    Tiled,
    /// Colour DONT_CARE; a background draw covers every pixel.
    DontCare,
    /// Pass 1 resolves and stores colour; pass 2 reads it for a post effect.
    TwoPass,
    /// Subpass 1 reads subpass 0's resolved colour as an input attachment.
    Subpass,
    /// `Tiled` through dynamic rendering instead of render-pass objects.
    Dynamic,
}

impl PassKind {
    pub const ALL: [PassKind; 7] = [
        PassKind::Baseline,
        PassKind::Load,
        PassKind::Tiled,
        PassKind::DontCare,
        PassKind::TwoPass,
        PassKind::Subpass,
        PassKind::Dynamic,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PassKind::Baseline => "baseline",
            PassKind::Load => "load",
            PassKind::Tiled => "tiled",
            PassKind::DontCare => "dont-care",
            PassKind::TwoPass => "two-pass",
            PassKind::Subpass => "subpass",
            PassKind::Dynamic => "dynamic",
        }
    }

    /// Whether the configuration draws the post-processed picture
    /// (`msaa-<n>-post.png`) rather than the plain one.
    pub fn is_post(self) -> bool {
        matches!(self, PassKind::TwoPass | PassKind::Subpass)
    }

    /// The configuration whose picture is blessed for the reference this
    /// configuration shares: `tiled` for the plain picture, `two-pass` for the
    /// post-processed one.
    pub fn canonical(self) -> PassKind {
        if self.is_post() {
            PassKind::TwoPass
        } else {
            PassKind::Tiled
        }
    }
}

impl fmt::Display for PassKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown pass name; lists the known ones.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown pass configuration `{0}` (known: baseline, load, tiled, dont-care, two-pass, subpass, dynamic)")]
pub struct UnknownPass(pub String);

impl FromStr for PassKind {
    type Err = UnknownPass;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PassKind::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownPass(s.to_string()))
    }
}

impl serde::Serialize for PassKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for PassKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}
