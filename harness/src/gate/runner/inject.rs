//! Faults injected into every case of a run from the command line
//! (`vkgate run --inject KIND`, `vkgate render --inject KIND`), chosen at run
//! time in the real renderer, never by editing code. Each kind states what
//! it changes and what must not change.

use std::fmt;
use std::str::FromStr;
use vkgate_renderer::{Fault, RenderConfig, SampleCount, SrgbFault};

/// One injected fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Injection {
    /// `slow-gpu=P%`: a fraction P of the draws is drawn a second time with
    /// depth compare LESS_OR_EQUAL. The picture stays the same bit for bit;
    /// the GPU does more work, which a driver cannot skip (the colour write
    /// mask is full). Calibrates the timing gate: B runs with it, A without.
    SlowGpu { fraction: f32 },
    /// `drop-secondary`: with more than one recording thread, the last
    /// secondary command buffer (the last piece of the draw order, the
    /// smallest where pieces are guided) is not executed, so its range of
    /// draws is missing. One thread draws correctly: only the comparison
    /// across thread counts (equivalence) or the reference can see it.
    DropSecondary,
    /// `viewport-shift=PX`: the whole picture moved right by PX pixels
    /// (1 or 0.5: beyond the sub-pixel freedom).
    ViewportShift { pixels: f32 },
    /// `lod-bias=L`: every texture sampled L levels off (outside the legal
    /// half level, e.g. 2).
    LodBias { levels: f32 },
    /// `nearest`: nearest-texel filtering of level 0 instead of the file's.
    Nearest,
    /// `v-flip`: the texture's V coordinate flipped.
    VFlip,
    /// `drop-draw`: the draw in the middle of the draw order left out.
    DropDraw,
    /// `clear-off=N`: the clear colour's red, green and blue N levels off.
    ClearOff { levels: u8 },
    /// `block`: a 4x4 block of inverted pixels in the picture's centre,
    /// after readback.
    Block,
    /// `swap-rb`: red and blue swapped after readback.
    SwapRb,
    /// `resolve-one-sample`: an MSAA resolve that returns one sample (the
    /// first of the standard pattern) instead of their average. Rendered as
    /// what that resolve produces: coverage and shading at sample 0's
    /// position, one sample per pixel (silhouettes without intermediate
    /// values). Invisible at MSAA 1.
    ResolveOneSample,
    /// `depth-off`: no depth test, so the later draw wins where surfaces
    /// overlap.
    DepthOff,
    /// `depth-reversed`: depth compare GREATER with depth cleared to 0: the
    /// farthest surface wins.
    DepthReversed,
    /// `cull-wrong-face`: back-face culling on with the front face taken as
    /// clockwise, so the faces towards the camera are culled.
    CullWrongFace,
    /// `srgb-skip`: the mesh's colour stored without the sRGB encode (as
    /// through a UNORM view).
    SrgbSkip,
    /// `srgb-double`: the sRGB encode applied twice.
    SrgbDouble,
    /// `material-swap`: the first and the last material drawn with each
    /// other's texture. Invisible with one material.
    MaterialSwap,
}

/// Every kind, as `--inject` takes it (for help texts and catalogues).
pub const KINDS: &str = "slow-gpu=P%, drop-secondary, viewport-shift=PX, lod-bias=L, nearest, v-flip, drop-draw, clear-off=N, block, swap-rb, resolve-one-sample, depth-off, depth-reversed, cull-wrong-face, srgb-skip, srgb-double, material-swap";

/// The kinds that take no value, as `--inject` spells them.
const PLAIN: [(&str, Injection); 13] = [
    ("drop-secondary", Injection::DropSecondary),
    ("nearest", Injection::Nearest),
    ("v-flip", Injection::VFlip),
    ("drop-draw", Injection::DropDraw),
    ("block", Injection::Block),
    ("swap-rb", Injection::SwapRb),
    ("resolve-one-sample", Injection::ResolveOneSample),
    ("depth-off", Injection::DepthOff),
    ("depth-reversed", Injection::DepthReversed),
    ("cull-wrong-face", Injection::CullWrongFace),
    ("srgb-skip", Injection::SrgbSkip),
    ("srgb-double", Injection::SrgbDouble),
    ("material-swap", Injection::MaterialSwap),
];

/// An `--inject` argument that does not parse.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--inject {given}: {why}")]
pub struct InjectionError {
    pub given: String,
    pub why: String,
}

impl FromStr for Injection {
    type Err = InjectionError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |why: &str| InjectionError {
            given: s.to_string(),
            why: why.to_string(),
        };
        let (kind, value) = s.split_once('=').unwrap_or((s, ""));
        match kind {
            "slow-gpu" => {
                let fraction = match value.strip_suffix('%') {
                    Some(p) => p.trim().parse::<f32>().map(|p| p / 100.0),
                    None => value.trim().parse::<f32>(),
                }
                .map_err(|_| err("expected slow-gpu=P% with P in (0, 100], e.g. slow-gpu=25%"))?;
                if !(fraction > 0.0 && fraction <= 1.0) {
                    return Err(err("the fraction must lie in (0, 100] %"));
                }
                Ok(Injection::SlowGpu { fraction })
            }
            "viewport-shift" => {
                let px = value.strip_suffix("px").unwrap_or(value);
                match px.trim().parse::<f32>() {
                    Ok(p) if p.is_finite() && p != 0.0 && p.abs() <= 64.0 => {
                        Ok(Injection::ViewportShift { pixels: p })
                    }
                    _ => Err(err("expected viewport-shift=PX with PX a non-zero number of pixels up to 64, e.g. viewport-shift=0.5px")),
                }
            }
            "lod-bias" => match value.trim().parse::<f32>() {
                Ok(l) if l.is_finite() && l != 0.0 && l.abs() <= 8.0 => {
                    Ok(Injection::LodBias { levels: l })
                }
                _ => Err(err(
                    "expected lod-bias=L with L a non-zero number of levels up to 8",
                )),
            },
            "clear-off" => match value.trim().parse::<u8>() {
                Ok(n) if n > 0 => Ok(Injection::ClearOff { levels: n }),
                _ => Err(err("expected clear-off=N with N in 1..=255")),
            },
            _ => match PLAIN.iter().find(|(name, _)| *name == kind) {
                Some(_) if s.contains('=') => Err(err(&format!("{kind} takes no value"))),
                Some(&(_, injection)) => Ok(injection),
                None => Err(err(&format!("unknown kind; known: {KINDS}"))),
            },
        }
    }
}

impl fmt::Display for Injection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Injection::SlowGpu { fraction } => write!(f, "slow-gpu={}%", fraction * 100.0),
            Injection::ViewportShift { pixels } => write!(f, "viewport-shift={pixels}px"),
            Injection::LodBias { levels } => write!(f, "lod-bias={levels}"),
            Injection::ClearOff { levels } => write!(f, "clear-off={levels}"),
            plain => {
                let name = PLAIN.iter().find(|(_, i)| i == plain).map(|(n, _)| *n);
                f.write_str(name.unwrap_or("?"))
            }
        }
    }
}

impl Injection {
    /// Applies the fault to a case's configuration.
    pub fn apply(&self, cfg: &mut RenderConfig) {
        match *self {
            Injection::SlowGpu { fraction } => cfg.faults.push(Fault::SlowGpu(fraction)),
            Injection::DropSecondary => cfg.faults.push(Fault::DropLastSecondary),
            Injection::ViewportShift { pixels } => cfg.variation.subpixel_jitter[0] += pixels,
            Injection::LodBias { levels } => {
                cfg.texture_override = Some(vkgate_renderer::TextureOverride {
                    filter: vkgate_renderer::TextureFilter::AsFile,
                    lod_bias_milli: (levels * 1000.0).round() as i32,
                })
            }
            Injection::Nearest => {
                cfg.texture_override = Some(vkgate_renderer::TextureOverride {
                    filter: vkgate_renderer::TextureFilter::Nearest,
                    lod_bias_milli: 0,
                })
            }
            Injection::VFlip => cfg.faults.push(Fault::FlipV),
            Injection::DropDraw => cfg.faults.push(Fault::DropMiddleDraw),
            Injection::ClearOff { levels } => {
                for c in &mut cfg.clear[..3] {
                    *c = if *c >= 128 {
                        *c - levels.min(*c)
                    } else {
                        c.saturating_add(levels)
                    };
                }
            }
            Injection::ResolveOneSample => {
                if let Some(at) = first_sample_position(cfg.samples) {
                    // A pixel centre shows what sample 0 saw: the picture
                    // moves by (centre - sample 0).
                    cfg.variation.subpixel_jitter[0] += 0.5 - at[0];
                    cfg.variation.subpixel_jitter[1] += 0.5 - at[1];
                    cfg.samples = SampleCount::X1;
                }
            }
            Injection::DepthOff => cfg.faults.push(Fault::DepthOff),
            Injection::DepthReversed => cfg.faults.push(Fault::DepthReversed),
            Injection::CullWrongFace => cfg.faults.push(Fault::CullWrongFace),
            Injection::SrgbSkip => cfg.faults.push(Fault::Srgb(SrgbFault::SkipEncode)),
            Injection::SrgbDouble => cfg.faults.push(Fault::Srgb(SrgbFault::EncodeTwice)),
            Injection::MaterialSwap => cfg.faults.push(Fault::SwapMaterials),
            Injection::Block | Injection::SwapRb => {}
        }
    }

    /// Applies a fault that strikes after readback to a picture.
    pub fn after_readback(&self, picture: &mut image::RgbaImage) {
        match self {
            Injection::Block => {
                let (cx, cy) = (picture.width() / 2, picture.height() / 2);
                for y in cy.saturating_sub(2)..(cy + 2).min(picture.height()) {
                    for x in cx.saturating_sub(2)..(cx + 2).min(picture.width()) {
                        let p = picture.get_pixel_mut(x, y);
                        for c in &mut p.0[..3] {
                            *c = 255 - *c;
                        }
                    }
                }
            }
            Injection::SwapRb => {
                for p in picture.pixels_mut() {
                    p.0.swap(0, 2);
                }
            }
            _ => {}
        }
    }
}

/// Sample 0 of the standard sample locations (Vulkan spec, "Multisampling",
/// standard sample locations), in pixels from the pixel's top-left corner;
/// None at one sample.
fn first_sample_position(samples: SampleCount) -> Option<[f32; 2]> {
    match samples {
        SampleCount::X1 => None,
        SampleCount::X2 => Some([0.75, 0.75]),
        SampleCount::X4 => Some([0.375, 0.125]),
        SampleCount::X8 => Some([0.5625, 0.3125]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_round_trips() {
        for (given, fraction) in [
            ("slow-gpu=25%", 0.25),
            ("slow-gpu=0.1", 0.1),
            ("slow-gpu=100%", 1.0),
        ] {
            let i: Injection = given.parse().unwrap();
            assert_eq!(i, Injection::SlowGpu { fraction });
            assert_eq!(i.to_string().parse::<Injection>().unwrap(), i);
        }
    }

    #[test]
    fn every_kind_of_the_catalogue_parses_and_round_trips() {
        for kind in KINDS.split(", ") {
            let given = kind
                .replace("=P%", "=25%")
                .replace("=PX", "=1px")
                .replace("=L", "=2")
                .replace("=N", "=8");
            let i: Injection = given.parse().unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(i.to_string().parse::<Injection>().unwrap(), i, "{given}");
            assert!(i.to_string().starts_with(kind.split('=').next().unwrap()));
        }
    }

    #[test]
    fn bad_input_names_the_argument() {
        assert_eq!(
            "drop-secondary".parse::<Injection>().unwrap().to_string(),
            "drop-secondary"
        );
        for given in [
            "drop-secondary=1",
            "slow-gpu",
            "slow-gpu=0%",
            "slow-gpu=150%",
            "slow-gpu=x",
            "fast-gpu=1%",
            "",
            "slow-gpu=NaN%",
        ] {
            let e = given.parse::<Injection>().unwrap_err();
            assert!(
                e.to_string().starts_with(&format!("--inject {given}: ")),
                "{e}"
            );
        }
    }
}
