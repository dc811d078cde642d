//! Textures: images (PNG, JPEG, BMP, read by the `image` crate) and a procedural
//! checker, looked up at a hit's uv and multiplied into a material's reflectance.
//!
//! Scene syntax, for any reflectance of a material (`ambient_texture`,
//! `diffuse_texture`, `specular_texture`, `transmission_texture`), multiplying that
//! reflectance (which is 1 when the material does not give it):
//! ```toml
//! diffuse_texture = "wood.png"
//! diffuse_texture = { checker = [8, 8], even = [1, 1, 1], odd = [0.1, 0.1, 0.1] }
//! ```
//! Shadow rays see a material's untextured transmission: a crossing carries no uv.
//!
//! Images are 8- or 16-bit sRGB, decoded to linear RGB once at load (palette's sRGB
//! transfer function). A lookup is bilinear between the four nearest texel centres,
//! wrapping around at the edges; v = 0 is the bottom row of the image and v = 1 its
//! top, as in OpenGL and the course's scenes. A texel becomes a spectrum through the
//! same upsampling as an RGB reflectance (`spectrum::rgb`), which is linear in the RGB
//! before its clamp to [0, 1]: the three basis spectra are tabulated once per packet,
//! so a texel costs three multiply-adds per lane.

use glam::Vec2;
use std::path::Path;

/// The largest texture file read.
pub const MAX_TEXTURE_BYTES: u64 = 512 << 20;
/// The largest texture, in texels.
pub const MAX_TEXELS: u64 = 1 << 28;

#[derive(Clone, Debug)]
pub enum Texture {
    Image(Image),
    /// `squares` checks across u and v, alternating `even` (where the square's
    /// indices add up to an even number, as at uv = 0) and `odd`.
    Checker {
        squares: Vec2,
        even: [f32; 3],
        odd: [f32; 3],
    },
}

/// An image in linear RGB, its rows from the bottom up.
#[derive(Clone, Debug)]
pub struct Image {
    width: usize,
    height: usize,
    texels: Vec<[f32; 3]>,
}

impl Image {
    /// Read and decode an image file.
    pub fn load(path: &Path) -> Result<Image, String> {
        let bytes = crate::input::read_bytes(path, MAX_TEXTURE_BYTES, "a texture").map_err(|e| e.to_string())?;
        let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .map_err(|e| format!("cannot read texture {}: {e}", path.display()))?;
        let Some(format) = reader.format() else {
            return Err(format!(
                "texture {} is not an image snell reads (PNG, JPEG or BMP)",
                path.display()
            ));
        };
        let decoded = reader
            .decode()
            .map_err(|e| format!("cannot decode texture {} ({format:?}): {e}", path.display()))?;
        let (w, h) = (decoded.width() as usize, decoded.height() as usize);
        if w == 0 || h == 0 || (w as u64) * (h as u64) > MAX_TEXELS {
            return Err(format!(
                "texture {} is {w}x{h}; textures must have at least one texel and at most {MAX_TEXELS}",
                path.display()
            ));
        }
        let rgb = decoded.to_rgb32f();
        let mut texels = vec![[0.0f32; 3]; w * h];
        for (x, y, p) in rgb.enumerate_pixels() {
            let lin: palette::LinSrgb<f32> = palette::Srgb::new(p[0], p[1], p[2]).into_linear();
            // Row 0 of the file is the top: store bottom-up.
            texels[(h - 1 - y as usize) * w + x as usize] = [lin.red, lin.green, lin.blue];
        }
        Ok(Image {
            width: w,
            height: h,
            texels,
        })
    }

    /// A texture from linear RGB texels, rows bottom-up (for tests and tools).
    pub fn from_texels(width: usize, height: usize, texels: Vec<[f32; 3]>) -> Option<Image> {
        (width > 0 && height > 0 && texels.len() == width * height).then_some(Image { width, height, texels })
    }

    /// Bilinear between texel centres, wrapping.
    fn bilinear(&self, uv: Vec2) -> [f32; 3] {
        let (w, h) = (self.width as f32, self.height as f32);
        let x = uv.x.rem_euclid(1.0) * w - 0.5;
        let y = uv.y.rem_euclid(1.0) * h - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |i: f32, n: usize| (i as i64).rem_euclid(n as i64) as usize;
        let (xa, xb) = (wrap(x0, self.width), wrap(x0 + 1.0, self.width));
        let (ya, yb) = (wrap(y0, self.height), wrap(y0 + 1.0, self.height));
        let t = |x: usize, y: usize| self.texels[y * self.width + x];
        let (a, b, c, d) = (t(xa, ya), t(xb, ya), t(xa, yb), t(xb, yb));
        std::array::from_fn(|k| {
            let bottom = a[k] + (b[k] - a[k]) * fx;
            let top = c[k] + (d[k] - c[k]) * fx;
            bottom + (top - bottom) * fy
        })
    }
}

impl Texture {
    /// The linear RGB at `uv`.
    #[inline]
    pub fn rgb(&self, uv: Vec2) -> [f32; 3] {
        match self {
            Texture::Image(img) => img.bilinear(uv),
            Texture::Checker { squares, even, odd } => {
                let i = (uv.x * squares.x).floor() as i64 + (uv.y * squares.y).floor() as i64;
                if i.rem_euclid(2) == 0 { *even } else { *odd }
            }
        }
    }
}

/// Textures by path, so that a file named by several materials is read once.
#[derive(Default)]
pub struct TextureCache {
    loaded: std::collections::HashMap<std::path::PathBuf, std::sync::Arc<Texture>>,
}

impl TextureCache {
    pub fn image(&mut self, path: &Path) -> Result<std::sync::Arc<Texture>, String> {
        if let Some(t) = self.loaded.get(path) {
            return Ok(t.clone());
        }
        let t = std::sync::Arc::new(Texture::Image(Image::load(path)?));
        self.loaded.insert(path.to_owned(), t.clone());
        Ok(t)
    }
}
