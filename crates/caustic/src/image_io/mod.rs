//! Image input/output: EXR (linear float), PFM, PNG (sRGB with exposure), and reading
//! EXR/HDR/PNG/JPEG/BMP/TGA into linear bitmaps. Writes are atomic (temp file + rename), so an
//! interrupted write never leaves a truncated image behind.

pub mod format;

use crate::math::color::{linear_to_srgb, srgb_to_linear};
use crate::math::Color;
use crate::texture::bitmap::SourceDepth;
use crate::texture::Bitmap;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: unsupported image format (expected .exr, .pfm, .png{read})", read = if *.reading { ", .hdr, .jpg, .bmp, .tga" } else { "" })]
    UnsupportedFormat { path: PathBuf, reading: bool },
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path}: image is {width}x{height}; expected a non-empty image")]
    Empty { path: PathBuf, width: usize, height: usize },
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> ImageError {
    ImageError::Io { path: path.to_path_buf(), message: e.to_string() }
}

fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// Writes `data` (row-major from the top-left) in the format given by the extension.
pub fn write_image(path: &Path, width: u32, height: u32, data: &[Color], exposure: f32) -> Result<(), ImageError> {
    match extension(path).as_str() {
        "exr" => write_exr(path, width, height, data),
        "pfm" => write_pfm(path, width, height, data),
        "png" => write_png(path, width, height, data, exposure),
        _ => Err(ImageError::UnsupportedFormat { path: path.to_path_buf(), reading: false }),
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("image");
    path.with_file_name(format!(".{name}.tmp{}", std::process::id()))
}

/// Runs `write` on a temporary sibling file, then renames it over `path`.
fn atomic_write(path: &Path, write: impl FnOnce(&Path) -> Result<(), ImageError>) -> Result<(), ImageError> {
    let tmp = temp_path(path);
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| io_err(path, e)),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// One named image channel (an AOV such as Mitsuba's `_arg_0.X` or `dd.y.T`), row-major from
/// the top-left.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    pub name: String,
    pub values: Vec<f32>,
}

/// Writes the image with extra named channels: an EXR gets R, G, B and every channel (32-bit
/// float, the names as given; EXR stores channels sorted by name, readers find them by name);
/// the other formats hold RGB only, so they get the image alone (callers say so).
pub fn write_image_channels(
    path: &Path,
    width: u32,
    height: u32,
    data: &[Color],
    channels: &[Channel],
    exposure: f32,
) -> Result<(), ImageError> {
    if channels.is_empty() || extension(path) != "exr" {
        return write_image(path, width, height, data, exposure);
    }
    use exr::prelude::*;
    let (w, h) = (width as usize, height as usize);
    let n = w * h;
    if let Some(c) = channels.iter().find(|c| c.values.len() != n || ["R", "G", "B"].contains(&c.name.as_str())) {
        return Err(io_err(path, format!("channel '{}' does not fit a {width}x{height} RGB image", c.name)));
    }
    let mut list: Vec<AnyChannel<FlatSamples>> = ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(k, name)| AnyChannel::new(*name, FlatSamples::F32(data.iter().map(|c| c.to_array()[k]).collect())))
        .collect();
    for c in channels {
        list.push(AnyChannel::new(c.name.as_str(), FlatSamples::F32(c.values.clone())));
    }
    let layer = Layer::new((w, h), LayerAttributes::default(), Encoding::FAST_LOSSLESS, AnyChannels::sort(list.into()));
    atomic_write(path, |tmp| Image::from_layer(layer).write().to_file(tmp).map_err(|e| io_err(path, e)))
}

/// [`write_image_channels`] in the film's output format ([`format`]): an EXR
/// gets the pixel format's colour channels (R G B, Y, or X Y Z), `A` from `alpha` when the
/// format has alpha (an error without it), then the extra channels, all stored as the
/// component format says (half or 32-bit float). Other file types get the RGB image alone
/// (callers say so). The default format (RGB, float32) writes what
/// [`write_image_channels`] writes.
#[allow(clippy::too_many_arguments)]
pub fn write_image_formatted(
    path: &Path,
    width: u32,
    height: u32,
    data: &[Color],
    alpha: Option<&[f32]>,
    channels: &[Channel],
    format: format::FilmFormat,
    exposure: f32,
) -> Result<(), ImageError> {
    use format::{ComponentFormat, PixelFormat};
    if format == format::FilmFormat::default() || extension(path) != "exr" {
        return write_image_channels(path, width, height, data, channels, exposure);
    }
    use exr::prelude::*;
    let (w, h) = (width as usize, height as usize);
    let n = w * h;
    if data.len() != n {
        return Err(io_err(path, format!("the image does not fit {width}x{height}")));
    }
    let mut planes: Vec<(String, Vec<f32>)> = match format.pixel {
        PixelFormat::Rgb | PixelFormat::Rgba => ["R", "G", "B"]
            .iter()
            .enumerate()
            .map(|(k, name)| (name.to_string(), data.iter().map(|c| c.to_array()[k]).collect()))
            .collect(),
        PixelFormat::Luminance | PixelFormat::LuminanceAlpha => {
            vec![("Y".to_string(), data.iter().map(|c| c.luminance()).collect())]
        }
        PixelFormat::Xyz | PixelFormat::Xyza => ["X", "Y", "Z"]
            .iter()
            .enumerate()
            .map(|(k, name)| (name.to_string(), data.iter().map(|c| format::srgb_to_xyz(*c)[k]).collect()))
            .collect(),
    };
    if format.pixel.has_alpha() {
        match alpha {
            Some(a) if a.len() == n => planes.push(("A".to_string(), a.to_vec())),
            _ => return Err(io_err(path, "the pixel format has alpha but no alpha channel was given")),
        }
    }
    for c in channels {
        if c.values.len() != n || planes.iter().any(|(name, _)| *name == c.name) {
            return Err(io_err(path, format!("channel '{}' does not fit a {width}x{height} image", c.name)));
        }
        planes.push((c.name.clone(), c.values.clone()));
    }
    let list: Vec<AnyChannel<FlatSamples>> = planes
        .into_iter()
        .map(|(name, v)| {
            let samples = match format.component {
                ComponentFormat::Float32 => FlatSamples::F32(v),
                ComponentFormat::Float16 => FlatSamples::F16(v.into_iter().map(half::f16::from_f32).collect()),
            };
            AnyChannel::new(name.as_str(), samples)
        })
        .collect();
    let layer = Layer::new((w, h), LayerAttributes::default(), Encoding::FAST_LOSSLESS, AnyChannels::sort(list.into()));
    atomic_write(path, |tmp| Image::from_layer(layer).write().to_file(tmp).map_err(|e| io_err(path, e)))
}

/// Every channel of an EXR's first layer, by name (R, G, B among them), in the file's order.
pub fn read_exr_channels(path: &Path) -> Result<(usize, usize, Vec<Channel>), ImageError> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| io_err(path, e))?;
    let layer = image.layer_data;
    let (w, h) = (layer.size.width(), layer.size.height());
    let channels = layer
        .channel_data
        .list
        .iter()
        .map(|c| Channel { name: c.name.to_string(), values: c.sample_data.values_as_f32().collect() })
        .collect();
    Ok((w, h, channels))
}

pub fn write_exr(path: &Path, width: u32, height: u32, data: &[Color]) -> Result<(), ImageError> {
    atomic_write(path, |tmp| {
        let w = width as usize;
        exr::prelude::write_rgb_file(tmp, w, height as usize, |x, y| {
            let c = data[y * w + x];
            (c.r, c.g, c.b)
        })
        .map_err(|e| io_err(path, e))
    })
}

/// Portable float map: little-endian, rows stored bottom-to-top.
pub fn write_pfm(path: &Path, width: u32, height: u32, data: &[Color]) -> Result<(), ImageError> {
    atomic_write(path, |tmp| {
        let mut buf = Vec::with_capacity(32 + data.len() * 12);
        buf.extend_from_slice(format!("PF\n{width} {height}\n-1.0\n").as_bytes());
        for y in (0..height as usize).rev() {
            for x in 0..width as usize {
                let c = data[y * width as usize + x];
                for v in [c.r, c.g, c.b] {
                    buf.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        let mut f = std::fs::File::create(tmp).map_err(|e| io_err(path, e))?;
        f.write_all(&buf).map_err(|e| io_err(path, e))?;
        f.sync_all().map_err(|e| io_err(path, e))
    })
}

/// 8-bit sRGB PNG; `exposure` in stops (value · 2^exposure before encoding).
pub fn write_png(path: &Path, width: u32, height: u32, data: &[Color], exposure: f32) -> Result<(), ImageError> {
    let scale = 2f32.powf(exposure);
    let mut bytes = Vec::with_capacity(data.len() * 3);
    for c in data {
        for v in [c.r, c.g, c.b] {
            let v = if v.is_finite() { (v * scale).max(0.0) } else { 0.0 };
            bytes.push((linear_to_srgb(v).clamp(0.0, 1.0) * 255.0 + 0.5) as u8);
        }
    }
    atomic_write(path, |tmp| {
        image::save_buffer_with_format(tmp, &bytes, width, height, image::ColorType::Rgb8, image::ImageFormat::Png)
            .map_err(|e| io_err(path, e))
    })
}

/// Reads an image as linear RGB. 8/16-bit formats are sRGB-decoded unless `raw`.
pub fn read_image(path: &Path, raw: bool) -> Result<Bitmap, ImageError> {
    read_image_with_depth(path, raw).map(|(b, _)| b)
}

/// [`read_image`], and the bit depth the file stored (for `bitmap`'s `format`).
pub fn read_image_with_depth(path: &Path, raw: bool) -> Result<(Bitmap, SourceDepth), ImageError> {
    let ext = extension(path);
    let (bitmap, depth) = match ext.as_str() {
        "exr" => (read_exr(path)?, SourceDepth::Float),
        "pfm" => (read_pfm(path)?, SourceDepth::Float),
        "hdr" | "png" | "jpg" | "jpeg" | "bmp" | "tga" => {
            let img = if ext == "hdr" { read_rgbe(path)? } else { image::open(path).map_err(|e| io_err(path, e))? };
            let is_float = ext == "hdr" || matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
            let is_16 = matches!(
                img.color(),
                image::ColorType::L16 | image::ColorType::La16 | image::ColorType::Rgb16 | image::ColorType::Rgba16
            );
            let depth = if is_float {
                SourceDepth::Float
            } else if is_16 {
                SourceDepth::U16
            } else {
                SourceDepth::U8
            };
            let rgb = img.to_rgb32f();
            let (w, h) = (rgb.width() as usize, rgb.height() as usize);
            let decode = !is_float && !raw;
            let data = rgb
                .pixels()
                .map(|p| {
                    let c = Color::new(p[0], p[1], p[2]);
                    if decode {
                        c.map(srgb_to_linear)
                    } else {
                        c
                    }
                })
                .collect();
            (Bitmap::new(w, h, data), depth)
        }
        _ => return Err(ImageError::UnsupportedFormat { path: path.to_path_buf(), reading: true }),
    };
    if bitmap.width == 0 || bitmap.height == 0 {
        return Err(ImageError::Empty { path: path.to_path_buf(), width: bitmap.width, height: bitmap.height });
    }
    Ok((bitmap, depth))
}

/// Radiance RGBE. The format's first line is `#?` and a program name: Mitsuba writes
/// `#?RGBE`, the image crate accepts only `#?RADIANCE`, so the name is replaced.
fn read_rgbe(path: &Path) -> Result<image::DynamicImage, ImageError> {
    let mut bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
    if bytes.starts_with(b"#?") && !bytes.starts_with(b"#?RADIANCE") {
        if let Some(end) = bytes.iter().position(|&b| b == b'\n') {
            bytes.splice(2..end, b"RADIANCE".iter().copied());
        }
    }
    image::load_from_memory_with_format(&bytes, image::ImageFormat::Hdr).map_err(|e| io_err(path, e))
}

fn read_exr(path: &Path) -> Result<Bitmap, ImageError> {
    use exr::prelude::*;
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            let w = res.width();
            let h = res.height();
            (w, h, vec![Color::BLACK; w * h])
        },
        |(w, _h, data), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            data[pos.y() * *w + pos.x()] = Color::new(r, g, b);
        },
    )
    .map_err(|e| io_err(path, e))?;
    let (w, h, data) = img.layer_data.channel_data.pixels;
    Ok(Bitmap::new(w, h, data))
}

fn read_pfm(path: &Path) -> Result<Bitmap, ImageError> {
    let bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
    let bad = |m: &str| io_err(path, format!("malformed PFM: {m}"));
    // Header: three whitespace-separated tokens after the magic.
    let mut tokens = Vec::new();
    let mut i = 0;
    while tokens.len() < 4 && i < bytes.len() {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        let s = i;
        while i < bytes.len() && !bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        tokens.push(String::from_utf8_lossy(&bytes[s..i]).to_string());
    }
    i += 1; // single whitespace after the scale
    if tokens.len() < 4 {
        return Err(bad("truncated header"));
    }
    let channels = match tokens[0].as_str() {
        "PF" => 3,
        "Pf" => 1,
        _ => return Err(bad("expected 'PF' or 'Pf'")),
    };
    let w: usize = tokens[1].parse().map_err(|_| bad("width"))?;
    let h: usize = tokens[2].parse().map_err(|_| bad("height"))?;
    let scale: f32 = tokens[3].parse().map_err(|_| bad("scale"))?;
    let le = scale < 0.0;
    let need = w.checked_mul(h).and_then(|n| n.checked_mul(channels * 4)).ok_or_else(|| bad("size"))?;
    if bytes.len() < i + need {
        return Err(bad("truncated data"));
    }
    let mut data = vec![Color::BLACK; w * h];
    let mut off = i;
    for y in (0..h).rev() {
        for x in 0..w {
            let mut v = [0.0f32; 3];
            for vc in v.iter_mut().take(channels) {
                let b = [bytes[off], bytes[off + 1], bytes[off + 2], bytes[off + 3]];
                *vc = if le { f32::from_le_bytes(b) } else { f32::from_be_bytes(b) };
                off += 4;
            }
            if channels == 1 {
                v = [v[0]; 3];
            }
            data[y * w + x] = Color::from_array(v);
        }
    }
    Ok(Bitmap::new(w, h, data))
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn exr_and_pfm_round_trip() {
        let dir = std::env::temp_dir().join(format!("caustic-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let data: Vec<Color> = (0..12).map(|i| Color::new(i as f32, 0.5 * i as f32, 100.0 + i as f32)).collect();
        for ext in ["exr", "pfm"] {
            let p = dir.join(format!("t.{ext}"));
            write_image(&p, 4, 3, &data, 0.0).unwrap();
            let b = read_image(&p, false).unwrap();
            assert_eq!((b.width, b.height), (4, 3));
            for (a, b) in data.iter().zip(&b.data) {
                assert!((a.r - b.r).abs() < 1e-4 && (a.b - b.b).abs() < 1e-3, "{ext}: {a:?} vs {b:?}");
            }
        }
        let extra = [Channel { name: "m2__arg_0.X".into(), values: (0..12).map(|i| i as f32 * 0.25).collect() }];
        let p = dir.join("c.exr");
        write_image_channels(&p, 4, 3, &data, &extra, 0.0).unwrap();
        let (w, h, ch) = read_exr_channels(&p).unwrap();
        assert_eq!((w, h), (4, 3));
        let names: Vec<&str> = ch.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["B", "G", "R", "m2__arg_0.X"]);
        assert_eq!(ch[3].values, extra[0].values);
        assert_eq!(ch[2].values[5], 5.0);
        let b = read_image(&p, false).unwrap();
        assert_eq!(b.data[7].b, 107.0);
        let png = dir.join("t.png");
        write_image(&png, 4, 3, &data, 0.0).unwrap();
        assert!(read_image(&png, false).is_ok());
        assert!(write_image(&dir.join("t.bmp"), 4, 3, &data, 0.0).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
