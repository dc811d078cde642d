//! 8-bit sRGB images: PNG previews, and PNG, BMP or JPEG as the output of a course
//! command line (`--out image.bmp`). Colours are clamped to [0, 1] and sRGB-encoded;
//! the EXR is the full result.

use super::{ImageInfo, ImageWriter, OutputError, write_atomically};
use crate::colour::{ColourSpace, srgb_encode};
use crate::film::Film;
use std::path::Path;

pub struct PngWriter;

/// 8-bit sRGB bytes of the film, row by row from the top.
fn srgb_bytes(film: &Film) -> Vec<u8> {
    film.rgb(ColourSpace::LinearSrgb)
        .iter()
        .flat_map(|px| px.map(|v| (srgb_encode(v) * 255.0 + 0.5) as u8))
        .collect()
}

/// BMP or JPEG (quality 95), by the output's extension, through the `image` crate.
pub struct EightBitWriter(pub image::ImageFormat);

impl ImageWriter for EightBitWriter {
    fn write(&self, film: &Film, _info: &ImageInfo, out: &Path) -> Result<(), OutputError> {
        let encode = |e: image::ImageError| OutputError::Encode {
            path: out.to_owned(),
            message: e.to_string(),
        };
        let img = image::RgbImage::from_raw(film.width, film.height, srgb_bytes(film)).ok_or_else(|| {
            OutputError::Encode {
                path: out.to_owned(),
                message: "the film's size and pixels disagree".into(),
            }
        })?;
        let mut file = std::io::Cursor::new(Vec::new());
        match self.0 {
            image::ImageFormat::Jpeg => {
                let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut file, 95);
                img.write_with_encoder(enc).map_err(encode)?;
            }
            f => img.write_to(&mut file, f).map_err(encode)?,
        }
        write_atomically(out, file.get_ref())
    }
}

impl ImageWriter for PngWriter {
    fn write(&self, film: &Film, _info: &ImageInfo, out: &Path) -> Result<(), OutputError> {
        let bytes = srgb_bytes(film);
        let encode = |e: png::EncodingError| OutputError::Encode {
            path: out.to_owned(),
            message: e.to_string(),
        };
        let mut file = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut file, film.width, film.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
            let mut w = enc.write_header().map_err(encode)?;
            w.write_image_data(&bytes).map_err(encode)?;
            w.finish().map_err(encode)?;
        }
        write_atomically(out, &file)
    }
}
