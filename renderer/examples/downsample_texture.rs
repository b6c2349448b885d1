//! Makes a smaller copy of a texture for a fixture: decodes it as vkgate
//! does, takes mip level N of vkgate's own chain (2x2 box filter in linear
//! light, applied N times) and writes it as a JPEG.
//!
//! Used once to make fixtures/mask/mask-1024.jpg from Image_0.jpg:
//!
//! ```text
//! cargo run -p vkgate-renderer --example downsample_texture -- \
//!     fixtures/mask/Image_0.jpg fixtures/mask/mask-1024.jpg 2 90
//! ```

use std::path::Path;
use vkgate_renderer::scene::{load_texture_file, TextureLimits};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output, level, quality] = args.as_slice() else {
        return Err("usage: downsample_texture IN OUT LEVEL JPEG_QUALITY".into());
    };
    let level: usize = level.parse()?;
    let quality: u8 = quality.parse()?;
    let tex = load_texture_file(Path::new(input), input, &TextureLimits::default())?;
    let (w, h) = ((tex.width >> level).max(1), (tex.height >> level).max(1));
    let rgba = tex.mips.get(level).ok_or("no such mip level")?;
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let file = std::io::BufWriter::new(std::fs::File::create(output)?);
    image::codecs::jpeg::JpegEncoder::new_with_quality(file, quality).encode(
        &rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )?;
    println!("{output}: {w}x{h}, quality {quality}");
    Ok(())
}
