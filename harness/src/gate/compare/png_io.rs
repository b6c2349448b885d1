//! PNG files: reference images and run artifacts (actual, diff).
//!
//! References come from disk and may be anything: missing, truncated, not a
//! PNG at all, or a PNG whose header claims a picture too large to decode.
//! Every such case is an [`ImageFileError`] whose message names the file and
//! the problem; nothing here panics or allocates what a header asks for
//! before checking it.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use image::codecs::png::{CompressionType, FilterType, PngDecoder, PngEncoder};
use image::{DynamicImage, ImageDecoder, ImageEncoder, ImageError, Limits, RgbaImage};

/// The largest width or height accepted (as a PNG header states it).
pub const MAX_DIMENSION: u32 = 16384;

/// The most bytes a decoded picture may take (1 GiB: a 16384x16384 RGBA8
/// picture, exactly).
pub const MAX_DECODED_BYTES: u64 = 1 << 30;

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// A PNG file that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ImageFileError {
    #[error("{}: no such file", path.display())]
    Missing { path: PathBuf },
    #[error("{}: cannot read: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    #[error("{}: not a PNG file ({found})", path.display())]
    NotPng { path: PathBuf, found: String },
    #[error("{}: truncated PNG: {detail}", path.display())]
    Truncated { path: PathBuf, detail: String },
    #[error("{}: malformed PNG: {detail}", path.display())]
    Malformed { path: PathBuf, detail: String },
    #[error("{}: PNG too large: {detail}", path.display())]
    TooLarge { path: PathBuf, detail: String },
    #[error("{}: unsupported PNG: {detail}", path.display())]
    Unsupported { path: PathBuf, detail: String },
    #[error("{}: is {actual_width}x{actual_height}, the case renders {expected_width}x{expected_height}", path.display())]
    WrongSize {
        path: PathBuf,
        actual_width: u32,
        actual_height: u32,
        expected_width: u32,
        expected_height: u32,
    },
    #[error("{}: cannot write: {source}", path.display())]
    Write { path: PathBuf, source: io::Error },
    #[error("{}: cannot encode PNG: {detail}", path.display())]
    Encode { path: PathBuf, detail: String },
}

impl ImageFileError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Missing { path }
            | Self::Read { path, .. }
            | Self::NotPng { path, .. }
            | Self::Truncated { path, .. }
            | Self::Malformed { path, .. }
            | Self::TooLarge { path, .. }
            | Self::Unsupported { path, .. }
            | Self::WrongSize { path, .. }
            | Self::Write { path, .. }
            | Self::Encode { path, .. } => path,
        }
    }
}

/// Reads a PNG as RGBA8.
///
/// Bounded: the header is checked (at most [`MAX_DIMENSION`] a side, at most
/// [`MAX_DECODED_BYTES`] decoded) before any pixel memory is allocated, and
/// the decoder runs under `image::Limits` as well.
///
/// Conversion: RGBA8 is returned as stored. Other PNGs are converted the way
/// `image` does: RGB8 gains alpha 255; grey and grey+alpha replicate grey
/// into R, G, B; palette and sub-byte depths are expanded; 16-bit channels are
/// rounded to the nearest 8-bit value. Sample values are kept as they are
/// (no gamma or colour-profile handling): a reference is sRGB-encoded like
/// the GPU's read-back.
/// The largest sidecar read (provenance, envelope): far above any real one.
const MAX_SIDECAR_BYTES: u64 = 1 << 20;

/// A small text file beside a reference (a provenance or envelope
/// sidecar), read only when it is a regular file of sane size: opening a
/// FIFO blocks until a writer comes, which hung a run and `bless`.
/// A missing file is `NotFound`, as `read_to_string` says it.
pub fn read_sidecar_text(path: &Path) -> io::Result<String> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(io::Error::other(
            "not a regular file (a FIFO, device or folder)",
        ));
    }
    if meta.len() > MAX_SIDECAR_BYTES {
        return Err(io::Error::other(format!(
            "{} bytes: too large for a sidecar",
            meta.len()
        )));
    }
    std::fs::read_to_string(path)
}

pub fn load_png(path: &Path) -> Result<RgbaImage, ImageFileError> {
    // Before opening: opening a FIFO blocks until a writer comes, which
    // would hang a case (with --no-isolation, the whole run).
    match std::fs::metadata(path) {
        Ok(meta) if !meta.is_file() => {
            return Err(ImageFileError::Read {
                path: path.to_owned(),
                source: io::Error::other("not a regular file (a FIFO, device or folder)"),
            })
        }
        _ => {}
    }
    let mut file = File::open(path).map_err(|source| match source.kind() {
        io::ErrorKind::NotFound => ImageFileError::Missing {
            path: path.to_owned(),
        },
        _ => ImageFileError::Read {
            path: path.to_owned(),
            source,
        },
    })?;
    check_header(path, &mut file)?;
    file.seek(SeekFrom::Start(0))
        .map_err(|source| read_error(path, source))?;

    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_DIMENSION);
    limits.max_image_height = Some(MAX_DIMENSION);
    // Slack above the picture itself for the decoder's own buffers.
    limits.max_alloc = Some(MAX_DECODED_BYTES + (64 << 20));
    let decoder =
        PngDecoder::with_limits(BufReader::new(file), limits).map_err(|e| decode_error(path, e))?;
    let (w, h) = decoder.dimensions();
    let total = decoder.total_bytes();
    if total > MAX_DECODED_BYTES {
        return Err(ImageFileError::TooLarge {
            path: path.to_owned(),
            detail: format!(
                "{w}x{h} {:?} needs {} MiB decoded, the limit is {} MiB",
                decoder.color_type(),
                total >> 20,
                MAX_DECODED_BYTES >> 20
            ),
        });
    }
    let image = DynamicImage::from_decoder(decoder).map_err(|e| decode_error(path, e))?;
    Ok(match image {
        DynamicImage::ImageRgba8(rgba) => rgba,
        other => other.to_rgba8(),
    })
}

/// Reads a reference PNG and checks that it has the size the case renders.
pub fn load_reference(
    path: &Path,
    expected_width: u32,
    expected_height: u32,
) -> Result<RgbaImage, ImageFileError> {
    let image = load_png(path)?;
    if image.dimensions() != (expected_width, expected_height) {
        return Err(ImageFileError::WrongSize {
            path: path.to_owned(),
            actual_width: image.width(),
            actual_height: image.height(),
            expected_width,
            expected_height,
        });
    }
    Ok(image)
}

/// Writes `image` as an RGBA8 PNG.
///
/// The PNG goes to a temporary file beside `path`, is flushed to disk, and
/// is then renamed over `path`, so that an interrupted run or a full disk
/// never leaves a half-written PNG under the final name (a reference read by
/// the next run, or an artifact a person opens). The parent directory must
/// exist.
pub fn save_png(path: &Path, image: &RgbaImage) -> Result<(), ImageFileError> {
    save(path, image, Kept::Durable)
}

/// How a PNG is kept.
#[derive(Clone, Copy, PartialEq)]
enum Kept {
    /// Best compression, and synced to disk before the rename: references
    /// and artifacts.
    Durable,
    /// Fast compression, left to the page cache (still written to a
    /// temporary and renamed, so never half-written under its name): every
    /// case's picture in `pictures/` (and, linked, in `actual/`), one per
    /// case, where the sync and the slow compression were most of the
    /// harness's own time per case. The journal, which holds the verdict
    /// and each picture's digest, is still synced; bless checks a picture
    /// against its digest before it takes it.
    Working,
}

/// [`save_png`] for a case's working picture (`pictures/`): see
/// [`Kept::Working`].
pub fn save_working_png(path: &Path, image: &RgbaImage) -> Result<(), ImageFileError> {
    save(path, image, Kept::Working)
}

/// Puts the PNG at `from` also at `to`: a hard link where the file system
/// allows (no second encoding), else a copy; replaced whole, as
/// [`save_png`] does. Not synced: what reads it checks its digest.
pub fn link_picture(from: &Path, to: &Path) -> Result<(), ImageFileError> {
    let temp = temp_beside(to)?;
    let linked = std::fs::hard_link(from, &temp)
        .or_else(|link| {
            std::fs::copy(from, &temp)
                .map(|_| ())
                .map_err(|copy| io::Error::new(copy.kind(), format!("{copy} (linking: {link})")))
        })
        .and_then(|()| std::fs::rename(&temp, to));
    linked.map_err(|source| {
        let _ = std::fs::remove_file(&temp);
        ImageFileError::Write {
            path: to.to_owned(),
            source,
        }
    })
}

/// A temporary name beside `path`, unique within this machine's run.
fn temp_beside(path: &Path) -> Result<std::path::PathBuf, ImageFileError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| ImageFileError::Write {
            path: path.to_owned(),
            source: io::Error::new(io::ErrorKind::InvalidInput, "the path names no file"),
        })?;
    Ok(path.with_file_name(format!(
        ".{name}.{}.{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )))
}

fn save(path: &Path, image: &RgbaImage, kept: Kept) -> Result<(), ImageFileError> {
    let temp = temp_beside(path)?;
    let result = write_png(&temp, image, kept).and_then(|()| {
        std::fs::rename(&temp, path).map_err(|source| ImageFileError::Write {
            path: path.to_owned(),
            source,
        })
    });
    if result.is_err() {
        // Best effort: the temporary may not exist if creating it failed.
        let _ = std::fs::remove_file(&temp);
    }
    result.map_err(|e| match e {
        // Report the file the caller asked for, not the temporary.
        ImageFileError::Write { source, .. } => ImageFileError::Write {
            path: path.to_owned(),
            source,
        },
        ImageFileError::Encode { detail, .. } => ImageFileError::Encode {
            path: path.to_owned(),
            detail,
        },
        other => other,
    })
}

fn write_png(temp: &Path, image: &RgbaImage, kept: Kept) -> Result<(), ImageFileError> {
    let write_error = |source| ImageFileError::Write {
        path: temp.to_owned(),
        source,
    };
    let file = File::create(temp).map_err(write_error)?;
    let mut out = BufWriter::new(file);
    let compression = match kept {
        Kept::Durable => CompressionType::Default,
        Kept::Working => CompressionType::Fast,
    };
    PngEncoder::new_with_quality(&mut out, compression, FilterType::Adaptive)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| match e {
            ImageError::IoError(source) => write_error(source),
            other => ImageFileError::Encode {
                path: temp.to_owned(),
                detail: other.to_string(),
            },
        })?;
    out.flush().map_err(write_error)?;
    let file = out.into_inner().map_err(|e| write_error(e.into_error()))?;
    match kept {
        Kept::Durable => file.sync_all().map_err(write_error),
        Kept::Working => Ok(()),
    }
}

/// Checks the signature and the IHDR chunk by hand, so that a file that is
/// not a PNG, or whose header claims an absurd size, is named as such before
/// the decoder sees it.
fn check_header(path: &Path, file: &mut File) -> Result<(), ImageFileError> {
    // Signature (8) + IHDR length (4) + type (4) + data (13) + CRC (4).
    let mut header = [0u8; 33];
    let mut len = 0;
    while len < header.len() {
        match file.read(&mut header[len..]) {
            Ok(0) => break,
            Ok(n) => len += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(source) => return Err(read_error(path, source)),
        }
    }
    let got = &header[..len];
    if len == 0 {
        return Err(ImageFileError::NotPng {
            path: path.to_owned(),
            found: "the file is empty".to_owned(),
        });
    }
    let sig_len = len.min(PNG_SIGNATURE.len());
    if got[..sig_len] != PNG_SIGNATURE[..sig_len] {
        return Err(ImageFileError::NotPng {
            path: path.to_owned(),
            found: format!("it starts with {}", describe_bytes(got)),
        });
    }
    if len < header.len() {
        return Err(ImageFileError::Truncated {
            path: path.to_owned(),
            detail: format!("the file is {len} bytes long and ends inside the PNG header"),
        });
    }
    if &header[12..16] != b"IHDR" {
        return Err(ImageFileError::Malformed {
            path: path.to_owned(),
            detail: format!(
                "the first chunk is {}, not IHDR",
                describe_bytes(&header[12..16])
            ),
        });
    }
    let width = u32::from_be_bytes([header[16], header[17], header[18], header[19]]);
    let height = u32::from_be_bytes([header[20], header[21], header[22], header[23]]);
    if width == 0 || height == 0 {
        return Err(ImageFileError::Malformed {
            path: path.to_owned(),
            detail: format!("the header says {width}x{height}"),
        });
    }
    if width > MAX_DIMENSION || height > MAX_DIMENSION {
        return Err(ImageFileError::TooLarge {
            path: path.to_owned(),
            detail: format!(
                "the header says {width}x{height}, the limit is {MAX_DIMENSION}x{MAX_DIMENSION}"
            ),
        });
    }
    let (bit_depth, colour_type) = (header[24], header[25]);
    // Samples a pixel once decoded (palette expands to RGB or RGBA: count 4).
    let samples: u64 = match colour_type {
        0 => 1,
        2 => 3,
        3 | 6 => 4,
        4 => 2,
        other => {
            return Err(ImageFileError::Malformed {
                path: path.to_owned(),
                detail: format!("the header gives colour type {other}, which PNG does not define"),
            })
        }
    };
    let bytes_per_sample: u64 = if bit_depth == 16 { 2 } else { 1 };
    let decoded = u64::from(width) * u64::from(height) * samples * bytes_per_sample;
    if decoded > MAX_DECODED_BYTES {
        return Err(ImageFileError::TooLarge {
            path: path.to_owned(),
            detail: format!(
                "the header says {width}x{height} at {bit_depth} bits x {samples} samples, \
                 {} MiB decoded; the limit is {} MiB",
                decoded >> 20,
                MAX_DECODED_BYTES >> 20
            ),
        });
    }
    Ok(())
}

/// Up to 8 bytes as hex and as ASCII (`.` for the unprintable), e.g.
/// `bytes 47 49 46 38 39 61 01 00 "GIF89a.."`.
fn describe_bytes(bytes: &[u8]) -> String {
    let shown = &bytes[..bytes.len().min(8)];
    let mut out = String::from("bytes");
    for b in shown {
        let _ = write!(out, " {b:02x}");
    }
    let text: String = shown
        .iter()
        .map(|&b| {
            if b.is_ascii_graphic() || b == b' ' {
                char::from(b)
            } else {
                '.'
            }
        })
        .collect();
    let _ = write!(out, " {text:?}");
    out
}

fn read_error(path: &Path, source: io::Error) -> ImageFileError {
    ImageFileError::Read {
        path: path.to_owned(),
        source,
    }
}

/// Sorts the decoder's errors into what a person can act on.
fn decode_error(path: &Path, error: ImageError) -> ImageFileError {
    let path = path.to_owned();
    match error {
        ImageError::IoError(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
            ImageFileError::Truncated {
                path,
                detail: "the file ends before the picture does".to_owned(),
            }
        }
        ImageError::IoError(source) => ImageFileError::Read { path, source },
        ImageError::Limits(e) => ImageFileError::TooLarge {
            path,
            detail: e.to_string(),
        },
        ImageError::Unsupported(e) => ImageFileError::Unsupported {
            path,
            detail: e.to_string(),
        },
        other => {
            let detail = other.to_string();
            // The png crate reports a stream that stops early as a decoding
            // error rather than an I/O one.
            let lower = detail.to_ascii_lowercase();
            if lower.contains("eof") || lower.contains("end of") || lower.contains("truncat") {
                ImageFileError::Truncated { path, detail }
            } else {
                ImageFileError::Malformed { path, detail }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_images::*;
    use super::*;

    /// A scratch directory of this test process, removed at drop.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Self {
            let dir =
                std::env::temp_dir().join(format!("vkgate-png-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).expect("scratch dir");
            Self(dir)
        }

        fn file(&self, name: &str, bytes: &[u8]) -> PathBuf {
            let path = self.0.join(name);
            std::fs::write(&path, bytes).expect("write scratch file");
            path
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    /// Signature + a valid IHDR chunk (correct CRC), nothing more.
    fn png_header(width: u32, height: u32, bit_depth: u8, colour_type: u8) -> Vec<u8> {
        let mut chunk = b"IHDR".to_vec();
        chunk.extend_from_slice(&width.to_be_bytes());
        chunk.extend_from_slice(&height.to_be_bytes());
        chunk.extend_from_slice(&[bit_depth, colour_type, 0, 0, 0]);
        let mut out = PNG_SIGNATURE.to_vec();
        out.extend_from_slice(&13u32.to_be_bytes());
        out.extend_from_slice(&chunk);
        out.extend_from_slice(&crc32(&chunk).to_be_bytes());
        out
    }

    fn encoded(image: &RgbaImage) -> Vec<u8> {
        let mut bytes = Vec::new();
        PngEncoder::new(&mut bytes)
            .write_image(
                image.as_raw(),
                image.width(),
                image.height(),
                image::ExtendedColorType::Rgba8,
            )
            .expect("encode");
        bytes
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_or_device_is_refused_without_opening_it() {
        let dir = std::env::temp_dir().join(format!("vkgate-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("ref.png");
        let _ = std::fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        let mut paths = vec![std::path::PathBuf::from("/dev/zero")];
        if made.is_ok_and(|s| s.success()) {
            paths.push(fifo.clone()); // opening it would block this test forever
        }
        for p in paths {
            let e = load_png(&p).unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_linked_picture_is_the_same_file_and_replaces_an_old_one() {
        let dir = Scratch::new("link");
        let (a, b) = (scene(9, 7), scene(7, 9));
        let (kept, actual) = (dir.0.join("kept.png"), dir.0.join("actual.png"));
        save_working_png(&kept, &a).unwrap();
        dir.file("actual.png", b"stale");
        link_picture(&kept, &actual).unwrap();
        assert_eq!(load_png(&actual).unwrap(), a);
        // A new picture under the kept name (a rerun) leaves the link
        // alone until it is linked again.
        save_working_png(&kept, &b).unwrap();
        assert_eq!(load_png(&actual).unwrap(), a);
        link_picture(&kept, &actual).unwrap();
        assert_eq!(load_png(&actual).unwrap(), b);
        let left: Vec<_> = std::fs::read_dir(&dir.0).unwrap().flatten().collect();
        assert_eq!(left.len(), 2, "no temporaries left: {left:?}");
        let e = link_picture(&dir.0.join("missing.png"), &actual).unwrap_err();
        assert!(e.to_string().contains("actual.png"), "{e}");
    }

    #[test]
    fn crc_matches_the_png_specification() {
        // The IEND chunk's CRC is fixed: AE 42 60 82.
        assert_eq!(crc32(b"IEND"), 0xAE42_6082);
    }

    #[test]
    fn round_trip() {
        let dir = Scratch::new("round-trip");
        let image = scene(37, 21);
        let path = dir.0.join("ref.png");
        save_png(&path, &image).expect("save");
        assert_eq!(load_png(&path).expect("load"), image);
        assert_eq!(load_reference(&path, 37, 21).expect("load"), image);
        // Overwriting works and leaves no temporary behind.
        save_png(&path, &solid(3, 3, [1, 2, 3, 4])).expect("save again");
        assert_eq!(load_png(&path).expect("load"), solid(3, 3, [1, 2, 3, 4]));
        let names: Vec<_> = std::fs::read_dir(&dir.0)
            .expect("list")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("ref.png")]);
    }

    #[test]
    fn a_missing_file_is_named() {
        let dir = Scratch::new("missing");
        let path = dir.0.join("nope.png");
        let e = load_png(&path).expect_err("missing");
        assert!(matches!(e, ImageFileError::Missing { .. }), "{e:?}");
        let text = e.to_string();
        assert!(
            text.contains("nope.png") && text.contains("no such file"),
            "{text}"
        );
    }

    #[test]
    fn a_truncated_file_is_named() {
        let dir = Scratch::new("truncated");
        let bytes = encoded(&noisy(64, 64, 1));
        for cut in [20, 33, 60, bytes.len() / 2, bytes.len() - 13] {
            let path = dir.file("cut.png", &bytes[..cut]);
            let e = load_png(&path).expect_err("truncated");
            let text = e.to_string();
            assert!(
                matches!(e, ImageFileError::Truncated { .. }),
                "cut at {cut}: {text}"
            );
            assert!(
                text.contains("cut.png") && text.contains("truncated"),
                "{text}"
            );
        }
    }

    #[test]
    fn non_png_bytes_are_named() {
        let dir = Scratch::new("not-png");
        let path = dir.file("photo.png", b"GIF89a\x01\x00\x01\x00");
        let e = load_png(&path).expect_err("not png");
        let text = e.to_string();
        assert!(matches!(e, ImageFileError::NotPng { .. }), "{text}");
        assert!(
            text.contains("photo.png") && text.contains("not a PNG"),
            "{text}"
        );
        assert!(
            text.contains("47 49 46 38 39 61 01 00 \"GIF89a..\""),
            "{text}"
        );

        let path = dir.file("empty.png", b"");
        let text = load_png(&path).expect_err("empty").to_string();
        assert!(
            text.contains("empty.png") && text.contains("empty"),
            "{text}"
        );

        let path = dir.file("binary.png", &[0xff, 0xd8, 0xff, 0xe0, 0, 0x10]);
        let text = load_png(&path).expect_err("jpeg").to_string();
        assert!(text.contains("bytes ff d8 ff e0"), "{text}");
    }

    #[test]
    fn a_huge_header_is_refused_from_the_header() {
        let dir = Scratch::new("huge");
        let mut bytes = png_header(100_000, 100_000, 8, 6);
        // Some IDAT-like garbage after it; it must never be read.
        bytes.extend_from_slice(&[0u8; 64]);
        let path = dir.file("huge.png", &bytes);
        let e = load_png(&path).expect_err("huge");
        let text = e.to_string();
        assert!(matches!(e, ImageFileError::TooLarge { .. }), "{text}");
        assert!(
            text.contains("huge.png") && text.contains("100000x100000"),
            "{text}"
        );
    }

    #[test]
    fn a_header_within_the_sides_but_over_the_byte_budget_is_refused() {
        // 16384x16384 RGBA16 would need 2 GiB decoded.
        let dir = Scratch::new("heavy");
        let mut bytes = png_header(16384, 16384, 16, 6);
        bytes.extend_from_slice(&[0u8; 64]);
        let path = dir.file("heavy.png", &bytes);
        let e = load_png(&path).expect_err("too heavy");
        let text = e.to_string();
        assert!(matches!(e, ImageFileError::TooLarge { .. }), "{text}");
        assert!(text.contains("heavy.png") && text.contains("MiB"), "{text}");
    }

    #[test]
    fn a_corrupt_chunk_is_malformed() {
        let dir = Scratch::new("corrupt");
        let mut bytes = png_header(4, 4, 8, 6);
        // Break the IHDR CRC.
        let last = bytes.len() - 1;
        bytes[last] ^= 0xff;
        bytes.extend_from_slice(&[0u8; 64]);
        let path = dir.file("crc.png", &bytes);
        let e = load_png(&path).expect_err("bad crc");
        assert!(e.to_string().contains("crc.png"), "{e}");
        assert!(
            !matches!(
                e,
                ImageFileError::Missing { .. } | ImageFileError::TooLarge { .. }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn a_reference_of_the_wrong_size_says_both_sizes() {
        let dir = Scratch::new("wrong-size");
        let path = dir.0.join("ref.png");
        save_png(&path, &solid(256, 256, [0, 0, 0, 255])).expect("save");
        let e = load_reference(&path, 512, 512).expect_err("wrong size");
        let text = e.to_string();
        assert!(text.contains("ref.png"), "{text}");
        assert!(
            text.contains("is 256x256, the case renders 512x512"),
            "{text}"
        );
    }

    #[test]
    fn rgb_grey_and_16_bit_pngs_are_converted() {
        let dir = Scratch::new("convert");
        let rgb = image::RgbImage::from_pixel(3, 2, image::Rgb([10, 20, 30]));
        let path = dir.0.join("rgb.png");
        rgb.save(&path).expect("save rgb");
        assert_eq!(
            load_png(&path).expect("rgb"),
            solid(3, 2, [10, 20, 30, 255])
        );

        let grey = image::GrayImage::from_pixel(2, 2, image::Luma([77]));
        let path = dir.0.join("grey.png");
        grey.save(&path).expect("save grey");
        assert_eq!(
            load_png(&path).expect("grey"),
            solid(2, 2, [77, 77, 77, 255])
        );

        let deep = image::ImageBuffer::<image::Rgba<u16>, _>::from_pixel(
            2,
            2,
            image::Rgba([65535, 0, 257 * 128, 65535]),
        );
        let path = dir.0.join("deep.png");
        deep.save(&path).expect("save 16-bit");
        assert_eq!(
            load_png(&path).expect("16-bit"),
            solid(2, 2, [255, 0, 128, 255])
        );
    }

    #[test]
    fn saving_into_a_missing_directory_names_the_file_and_leaves_nothing() {
        let dir = Scratch::new("no-dir");
        let path = dir.0.join("absent").join("diff.png");
        let e = save_png(&path, &solid(2, 2, [0; 4])).expect_err("no dir");
        let text = e.to_string();
        assert!(
            text.contains("diff.png") && text.contains("cannot write"),
            "{text}"
        );
        assert!(!text.contains(".tmp"), "{text}");
    }
}
