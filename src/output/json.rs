//! The film as JSON: every pixel's XYZ and its RGBA exactly as the EXR stores them,
//! for tests that check the EXR against snell's own values, and for debugging.
//!
//! `{"width": w, "height": h, "colour_space": "srgb", "xyz": [[x, y, z], …],
//! "rgba": [[r, g, b, a], …]}`, pixels row by row from the top. Floats are printed
//! in their shortest form that reads back to the same bits.

use super::{ImageInfo, ImageWriter, OutputError, write_text_atomically};
use crate::film::Film;
use std::path::Path;

pub struct FilmJsonWriter;

#[derive(serde::Serialize)]
struct FilmJson<'a> {
    width: u32,
    height: u32,
    colour_space: &'a str,
    xyz: &'a [[f64; 3]],
    rgba: Vec<[f32; 4]>,
}

impl ImageWriter for FilmJsonWriter {
    fn write(&self, film: &Film, info: &ImageInfo, out: &Path) -> Result<(), OutputError> {
        let rgba = film
            .rgb_adapted(info.colour_space, info.adapt)
            .iter()
            .zip(film.alpha(info.alpha_is_coverage))
            .map(|([r, g, b], a)| [*r, *g, *b, a])
            .collect();
        let doc = FilmJson {
            width: film.width,
            height: film.height,
            colour_space: info.colour_space.key(),
            xyz: &film.xyz,
            rgba,
        };
        let text = serde_json::to_string(&doc).map_err(|e| OutputError::Encode {
            path: out.to_owned(),
            message: e.to_string(),
        })?;
        write_text_atomically(out, &text)
    }
}
