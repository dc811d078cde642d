//! 8-bit sRGB PNG previews (clamped, for docs and quick looks; the EXR is the result).

use super::{ImageInfo, ImageWriter, OutputError, write_atomically};
use crate::colour::{ColourSpace, srgb_encode};
use crate::film::Film;
use std::path::Path;

pub struct PngWriter;

impl ImageWriter for PngWriter {
    fn write(&self, film: &Film, _info: &ImageInfo, out: &Path) -> Result<(), OutputError> {
        let bytes: Vec<u8> = film
            .rgb(ColourSpace::LinearSrgb)
            .iter()
            .flat_map(|px| px.map(|v| (srgb_encode(v) * 255.0 + 0.5) as u8))
            .collect();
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
