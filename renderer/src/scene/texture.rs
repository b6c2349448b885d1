//! Texture decoding (PNG, JPEG) under bounded limits, to RGBA8 sRGB with a
//! full mip chain.
//!
//! Why limits: a texture is untrusted input, and a PNG header can claim
//! 100000x100000 pixels in a few dozen bytes. The size is checked from the
//! header, before any pixel buffer is allocated, and `image::Limits` bounds
//! what the decoder itself may allocate.

use super::mip::{build_mip_chain, linear_f32_to_srgb};
use super::Texture;
use image::ImageDecoder;
use std::io::Cursor;
use std::path::Path;

/// Bounds on texture decoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TextureLimits {
    /// Largest accepted width and height, in pixels.
    pub max_width: u32,
    pub max_height: u32,
    /// Largest accepted decoded size (RGBA8 level 0, and the decoder's own
    /// allocations), in bytes.
    pub max_decoded_bytes: u64,
}

impl Default for TextureLimits {
    fn default() -> Self {
        TextureLimits {
            max_width: 16384,
            max_height: 16384,
            max_decoded_bytes: 512 << 20,
        }
    }
}

/// Why a texture was not decoded. Display is a lowercase fragment; the
/// caller adds the texture's name and who referenced it.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    #[error("cannot read file: {0}")]
    Io(String),
    #[error("unrecognised image format (expected png or jpeg)")]
    UnknownFormat,
    #[error("image is {width}x{height}, larger than the limit of {max_width}x{max_height}")]
    TooLarge {
        width: u32,
        height: u32,
        max_width: u32,
        max_height: u32,
    },
    #[error(
        "image is {width}x{height}: {bytes} bytes decoded, more than the limit of {max} bytes"
    )]
    TooManyBytes {
        width: u32,
        height: u32,
        bytes: u64,
        max: u64,
    },
    #[error("image has zero size")]
    Empty,
    #[error("cannot decode image: {0}")]
    Decode(String),
}

/// Reads and decodes a texture file; `name` is what [`Texture::name`] gets.
pub fn load_texture_file(
    path: &Path,
    name: &str,
    limits: &TextureLimits,
) -> Result<Texture, TextureError> {
    let bytes = read_regular_file(path).map_err(|e| TextureError::Io(e.to_string()))?;
    decode_texture(&bytes, name, limits)
}

/// The largest mesh file read, and what it comes from: `set`
/// (`--max-mesh-bytes`), else a quarter of this machine's memory. Measured
/// on the 890 MB seed-scale OBJ (`vkgate load-bench`): loading peaks at
/// 0.63× the file, and the first frame on lavapipe, whose device memory is
/// the host's, at 2.4×.
pub fn max_mesh_bytes(set: Option<u64>) -> (u64, &'static str) {
    if let Some(n) = set {
        return (n, "--max-mesh-bytes");
    }
    // Read once: the machine's memory does not change under a run.
    static FROM_MEMORY: std::sync::OnceLock<(u64, &'static str)> = std::sync::OnceLock::new();
    *FROM_MEMORY.get_or_init(|| {
        let total = std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|m| {
                m.lines()
                    .find_map(|l| l.strip_prefix("MemTotal:"))
                    .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            })
            .map(|kb| kb * 1024);
        match total {
            Some(t) => (
                (t / 4).max(256 << 20),
                "a quarter of this machine's memory; --max-mesh-bytes sets it",
            ),
            None => (4 << 30, "the default; --max-mesh-bytes sets it"),
        }
    })
}

/// Reads the mesh file itself (a glTF), as a scene error naming it.
pub(crate) fn read_mesh_file(path: &Path, max: Option<u64>) -> Result<Vec<u8>, super::SceneError> {
    let (file, len) = open_mesh_file(path, max)?;
    let mut out = Vec::with_capacity(len.min(1 << 30) as usize);
    use std::io::Read;
    file.take(len).read_to_end(&mut out).map_err(|e| {
        super::SceneError::new(
            path,
            super::SceneErrorKind::Io {
                what: "file".into(),
                error: e.to_string(),
            },
        )
    })?;
    Ok(out)
}

/// Opens a mesh file to stream it: a regular file no larger than the mesh
/// limit (refused before anything is read), with its length; reading stops
/// there (pseudo-files that claim to be regular read without end).
pub(crate) fn open_mesh_file(
    path: &Path,
    max: Option<u64>,
) -> Result<(std::fs::File, u64), super::SceneError> {
    let io_error = |error: String| {
        super::SceneError::new(
            path,
            super::SceneErrorKind::Io {
                what: "file".into(),
                error,
            },
        )
    };
    let (max, why) = max_mesh_bytes(max);
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_file() && meta.len() > max {
            return Err(super::SceneError::new(
                path,
                super::SceneErrorKind::Io {
                    what: "file".into(),
                    error: format!(
                        "{} bytes, above the {max} bytes a mesh may have here ({why})",
                        meta.len()
                    ),
                },
            ));
        }
    }
    let meta = std::fs::metadata(path).map_err(|e| io_error(e.to_string()))?;
    if !meta.is_file() {
        return Err(io_error("not a regular file".into()));
    }
    let file = std::fs::File::open(path).map_err(|e| io_error(e.to_string()))?;
    Ok((file, meta.len()))
}

/// Reads a file that a mesh names, refusing devices and FIFOs (a texture
/// path of `/dev/zero` would otherwise read forever).
pub(crate) fn read_regular_file(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    // Read no more than the size the file system reports: pseudo-files such
    // as /proc/self/pagemap claim to be regular, report 0 bytes and read
    // almost without end.
    let mut out = Vec::with_capacity(meta.len().min(1 << 30) as usize);
    std::fs::File::open(path)?
        .take(meta.len())
        .read_to_end(&mut out)?;
    Ok(out)
}

/// Decodes PNG or JPEG bytes (format sniffed from the content, not a file
/// name) to an RGBA8 sRGB [`Texture`] with its full mip chain.
///
/// The pixel values are taken as sRGB whatever the file says (gAMA/iCCP
/// chunks are ignored): glTF and OBJ base-colour textures are sRGB by
/// definition.
pub fn decode_texture(
    bytes: &[u8],
    name: &str,
    limits: &TextureLimits,
) -> Result<Texture, TextureError> {
    let reader = |limits: image::Limits| -> Result<_, TextureError> {
        let mut r = image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| TextureError::Io(e.to_string()))?;
        if r.format().is_none() {
            return Err(TextureError::UnknownFormat);
        }
        r.limits(limits);
        r.into_decoder().map_err(decode_error)
    };
    // First read only the header, without limits, so that the message can
    // say how large the image claims to be (image's own limit error does
    // not); nothing is allocated for pixels yet.
    let (width, height) = reader(image::Limits::no_limits())?.dimensions();
    check_size(width, height, limits)?;
    // Then decode under limits, which also bound the decoder's allocations.
    let mut image_limits = image::Limits::default();
    image_limits.max_image_width = Some(limits.max_width);
    image_limits.max_image_height = Some(limits.max_height);
    image_limits.max_alloc = Some(limits.max_decoded_bytes);
    let decoder = reader(image_limits)?;
    let image = image::DynamicImage::from_decoder(decoder).map_err(decode_error)?;
    let rgba = image.into_rgba8();
    // Level 0 is exactly width * height * 4 bytes by construction of RgbaImage.
    let (width, height) = rgba.dimensions();
    Ok(Texture {
        name: name.to_owned(),
        width,
        height,
        mips: build_mip_chain(width, height, rgba.into_raw()),
    })
}

fn check_size(width: u32, height: u32, limits: &TextureLimits) -> Result<(), TextureError> {
    if width == 0 || height == 0 {
        return Err(TextureError::Empty);
    }
    if width > limits.max_width || height > limits.max_height {
        return Err(TextureError::TooLarge {
            width,
            height,
            max_width: limits.max_width,
            max_height: limits.max_height,
        });
    }
    let bytes = u64::from(width) * u64::from(height) * 4;
    if bytes > limits.max_decoded_bytes {
        return Err(TextureError::TooManyBytes {
            width,
            height,
            bytes,
            max: limits.max_decoded_bytes,
        });
    }
    Ok(())
}

fn decode_error(e: image::ImageError) -> TextureError {
    match e {
        image::ImageError::Unsupported(_) => TextureError::UnknownFormat,
        other => TextureError::Decode(other.to_string()),
    }
}

/// A 1x1 texture of one colour: `rgb` in linear light (0..=1, sRGB-encoded
/// here), `alpha` linear.
pub(crate) fn solid_texture(name: String, rgb: [f32; 3], alpha: f32) -> Texture {
    let a = if alpha.is_nan() {
        1.0
    } else {
        alpha.clamp(0.0, 1.0)
    };
    let px = vec![
        linear_f32_to_srgb(rgb[0]),
        linear_f32_to_srgb(rgb[1]),
        linear_f32_to_srgb(rgb[2]),
        (a * 255.0).round() as u8,
    ];
    Texture {
        name,
        width: 1,
        height: 1,
        mips: vec![px],
    }
}

/// Multiplies level 0 by a linear RGBA factor (glTF `baseColorFactor`) and
/// rebuilds the chain. Colour is multiplied in linear light through the same
/// deterministic tables as the mip chain.
pub(crate) fn apply_factor(tex: &Texture, factor: [f32; 4]) -> Texture {
    use super::mip::{linear_to_srgb, srgb_to_linear, LINEAR_ONE};
    // Factor in 2^16 fixed point; clamp so the products fit u64 trivially.
    let fixed = factor.map(|f| {
        let f = if f.is_nan() { 0.0 } else { f.clamp(0.0, 1.0) };
        (f * 65536.0).round() as u64
    });
    let level0 = tex.mips.first().map(Vec::as_slice).unwrap_or(&[]);
    let out: Vec<u8> = level0
        .chunks_exact(4)
        .flat_map(|p| {
            let mut q = [0u8; 4];
            for c in 0..3 {
                let l = (u64::from(srgb_to_linear(p[c])) * fixed[c] + 32768) >> 16;
                q[c] = linear_to_srgb(l.min(u64::from(LINEAR_ONE)) as u32);
            }
            q[3] = ((u64::from(p[3]) * fixed[3] + 32768) >> 16).min(255) as u8;
            q
        })
        .collect();
    Texture {
        name: tex.name.clone(),
        width: tex.width,
        height: tex.height,
        mips: build_mip_chain(tex.width, tex.height, out),
    }
}
