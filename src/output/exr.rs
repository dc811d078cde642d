//! Linear OpenEXR output: float32 R, G, B, A with the `chromaticities` attribute and
//! snell's render settings as metadata (docs/output.md).

use super::{ImageInfo, ImageWriter, OutputError, write_atomically};
use crate::film::Film;
use exr::meta::attribute::{AttributeValue, Chromaticities, Text};
use exr::prelude::*;
use std::path::Path;
use std::result::Result;

pub struct ExrWriter;

/// ZIP in blocks of 16 scan lines: lossless, compact, and what compositing
/// applications write by default. (PIZ measured no faster here on noisy renders.)
const ENCODING: Encoding = Encoding::SMALL_LOSSLESS;

impl ImageWriter for ExrWriter {
    fn write(&self, film: &Film, info: &ImageInfo, out: &Path) -> Result<(), OutputError> {
        let rgb = film.rgb(info.colour_space);
        let alpha: Vec<f32> = film.alpha(info.background_is_black).collect();
        let width = film.width as usize;
        let pixels = |pos: Vec2<usize>| {
            let i = pos.y() * width + pos.x();
            let [r, g, b] = rgb[i];
            (r, g, b, alpha[i])
        };
        let mut attrs = LayerAttributes {
            software_name: Some(Text::from(concat!("snell ", env!("CARGO_PKG_VERSION")))),
            ..LayerAttributes::default()
        };
        let s = &info.settings;
        let mut put = |k: &str, v: AttributeValue| {
            attrs.other.insert(Text::from(k), v);
        };
        put("snell:scene", AttributeValue::Text(Text::from(info.scene.as_str())));
        put("snell:spp", AttributeValue::I32(s.spp as i32));
        put("snell:wavelengths", AttributeValue::I32(s.wavelengths as i32));
        put(
            "snell:wavelengthSampling",
            AttributeValue::Text(Text::from(format!("{:?}", s.sampling).to_lowercase().as_str())),
        );
        if let Some(alpha) = info.scene_weight {
            put("snell:wavelengthSceneWeight", AttributeValue::F32(alpha as f32));
        }
        put("snell:maxDepth", AttributeValue::I32(s.max_depth as i32));
        put("snell:cutoff", AttributeValue::F32(s.cutoff));
        put(
            "snell:seed",
            AttributeValue::Text(Text::from(s.seed.to_string().as_str())),
        );
        put(
            "snell:mode",
            AttributeValue::Text(Text::from(format!("{:?}", s.mode).to_lowercase().as_str())),
        );
        put(
            "snell:colourSpace",
            AttributeValue::Text(Text::from(info.colour_space.key())),
        );

        let layer = Layer::new(
            (width, film.height as usize),
            attrs,
            ENCODING,
            SpecificChannels::rgba(pixels),
        );
        let mut image = Image::from_layer(layer);
        let c = info.colour_space.chromaticities();
        let xy = |v: [f64; 2]| Vec2(v[0] as f32, v[1] as f32);
        image.attributes.chromaticities = Some(Chromaticities {
            red: xy(c.red),
            green: xy(c.green),
            blue: xy(c.blue),
            white: xy(c.white),
        });
        let encode = |message: String| OutputError::Encode {
            path: out.to_owned(),
            message,
        };
        let mut bytes = std::io::Cursor::new(Vec::new());
        compress(&image, info.threads, &mut bytes).map_err(|e| encode(e.to_string()))?;
        let mut bytes = bytes.into_inner();
        sort_header_attributes(&mut bytes).map_err(|m| encode(m.into()))?;
        write_atomically(out, &bytes)
    }
}

/// Encode `image` into `out`, compressing its blocks on `threads` threads (all
/// cores when None). This is the exr crate's own `to_buffered`, but with a pool of
/// the size asked for: the crate's pool always has a thread per core.
fn compress<'img, L>(
    image: &'img Image<L>,
    threads: Option<usize>,
    out: &mut std::io::Cursor<Vec<u8>>,
) -> exr::error::UnitResult
where
    L: exr::image::write::layers::WritableLayers<'img>,
{
    use exr::block::writer::{ChunksWriter, ParallelBlocksCompressor};
    use exr::image::write::layers::LayersWriter;
    let headers = image.write().infer_meta_data();
    let layers = image.layer_data.create_writer(&headers);
    exr::block::write(out, headers, true, |meta, chunk_writer| {
        let blocks = meta.collect_ordered_block_data(|block| layers.extract_uncompressed_block(&meta.headers, block));
        let pool = || {
            let mut b = rayon::ThreadPoolBuilder::new();
            if let Some(n) = threads {
                b = b.num_threads(n);
            }
            b.build()
        };
        // None when compression would not pay (an uncompressed file) or no pool
        // could be made: then one thread, as the crate does.
        let mut writer = chunk_writer.on_progress(|_| ());
        if let Some(mut parallel) = ParallelBlocksCompressor::new_with_thread_pool(&meta, &mut writer, pool) {
            for (index, block) in blocks {
                parallel.add_block_to_compression_queue(index, block)?;
            }
            return Ok(());
        }
        writer.compress_all_blocks_sequential(&meta, blocks)
    })
}

/// Put the header's attributes in name order, in place.
///
/// The exr crate writes custom attributes in `HashMap` order, which changes from run to
/// run; sorting them (as the OpenEXR library itself stores them) makes the file's bytes
/// depend only on the image. The header keeps its length, so the offset table that
/// follows stays valid. Single-part files only: a header is the 8-byte magic and
/// version, then `name\0 type\0 size:i32le value` records, ended by a zero byte.
fn sort_header_attributes(bytes: &mut [u8]) -> Result<(), &'static str> {
    const MULTIPART: u32 = 0x1000;
    let word = |at: usize| -> Result<[u8; 4], &'static str> {
        bytes
            .get(at..at + 4)
            .ok_or("short header")?
            .try_into()
            .map_err(|_| "short header")
    };
    if u32::from_le_bytes(word(4)?) & MULTIPART != 0 {
        return Err("multi-part files are not supported");
    }
    let cstr_end = |from: usize| {
        bytes
            .get(from..)
            .and_then(|b| b.iter().position(|c| *c == 0))
            .map(|i| from + i)
            .ok_or("unterminated header")
    };
    let mut records: Vec<(Vec<u8>, Vec<u8>)> = Vec::new();
    let mut pos = 8;
    while *bytes.get(pos).ok_or("unterminated header")? != 0 {
        let name_end = cstr_end(pos)?;
        let size_at = cstr_end(name_end + 1)? + 1;
        let size = usize::try_from(i32::from_le_bytes(word(size_at)?)).map_err(|_| "negative attribute size")?;
        let end = size_at + 4 + size;
        if end > bytes.len() {
            return Err("attribute runs past the end of the file");
        }
        records.push((bytes[pos..name_end].to_vec(), bytes[pos..end].to_vec()));
        pos = end;
    }
    records.sort_by(|a, b| a.0.cmp(&b.0));
    let mut at = 8;
    for (_, record) in records {
        bytes[at..at + record.len()].copy_from_slice(&record);
        at += record.len();
    }
    Ok(())
}

/// Read the RGBA pixels of an EXR written by snell (for tests and tools): width,
/// height, and pixels row by row from the top.
pub fn read_exr_rgba(path: &Path) -> Result<(usize, usize, Vec<[f32; 4]>), exr::error::Error> {
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (
                resolution.width(),
                vec![[0f32; 4]; resolution.width() * resolution.height()],
            )
        },
        |(w, px), pos, (r, g, b, a): (f32, f32, f32, f32)| px[pos.y() * *w + pos.x()] = [r, g, b, a],
    )?;
    let size = image.layer_data.size;
    Ok((size.width(), size.height(), image.layer_data.channel_data.pixels.1))
}
