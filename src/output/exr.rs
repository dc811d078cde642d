//! Linear OpenEXR output (docs/output.md): R, G, B, A, the data passes, Cryptomatte
//! and spectral layers in one part, float32 or half, with the `chromaticities` and
//! `colorInteropID` attributes, the data and display windows of a crop, and every
//! setting that changes pixels as metadata.

use super::{ImageInfo, ImageWriter, OutputError, cryptomatte, write_atomically};
use crate::film::Film;
use exr::meta::attribute::{AttributeValue, Chromaticities, Text};
use exr::prelude::*;
use half::f16;
use std::path::Path;
use std::result::Result;

pub struct ExrWriter;

/// The compression `--compression` chooses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Codec {
    /// Uncompressed: the default, since any compression costs more than 5% of a
    /// short render's time (docs/output.md has the measurements).
    #[default]
    None,
    /// RLE: fast, for flat images.
    Rle,
    /// ZIP per scan line.
    Zips,
    /// ZIP in blocks of 16 scan lines: lossless and compact, what compositing
    /// applications write by default.
    Zip,
    /// PIZ wavelets (lossless).
    Piz,
    /// PXR24: float32 rounded to 24 bits (lossy), then ZIP.
    Pxr24,
}

impl Codec {
    fn compression(self) -> Compression {
        match self {
            Codec::None => Compression::Uncompressed,
            Codec::Rle => Compression::RLE,
            Codec::Zips => Compression::ZIP1,
            Codec::Zip => Compression::ZIP16,
            Codec::Piz => Compression::PIZ,
            Codec::Pxr24 => Compression::PXR24,
        }
    }
}

/// One channel to write, with its values (one per pixel) and whether it stays f32.
struct Chan {
    name: String,
    values: Vec<f32>,
    keep_f32: bool,
}

impl ImageWriter for ExrWriter {
    fn write(&self, film: &Film, info: &ImageInfo, out: &Path) -> Result<(), OutputError> {
        let encode = |message: String| OutputError::Encode {
            path: out.to_owned(),
            message,
        };
        let _ = encode;
        let image = exr_image(film, info)?;
        encode_and_write(&image, info.threads, out)
    }
}

/// The bytes of the EXR file for `film`, in memory (for the fuzzers and tests).
pub fn exr_bytes(film: &Film, info: &ImageInfo) -> Result<Vec<u8>, OutputError> {
    let image = exr_image(film, info)?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    compress(&image, Some(1), &mut bytes).map_err(|e| OutputError::Encode {
        path: "(memory)".into(),
        message: e.to_string(),
    })?;
    let mut bytes = bytes.into_inner();
    sort_header_attributes(&mut bytes).map_err(|m| OutputError::Encode {
        path: "(memory)".into(),
        message: m.into(),
    })?;
    Ok(bytes)
}

/// Encode an image (on `threads` threads), sort its header and write it atomically.
pub(super) fn encode_and_write<'img, L>(
    image: &'img Image<L>,
    threads: Option<usize>,
    out: &Path,
) -> Result<(), OutputError>
where
    L: exr::image::write::layers::WritableLayers<'img>,
{
    let encode = |message: String| OutputError::Encode {
        path: out.to_owned(),
        message,
    };
    let mut bytes = std::io::Cursor::new(Vec::new());
    compress(image, threads, &mut bytes).map_err(|e| encode(e.to_string()))?;
    let mut bytes = bytes.into_inner();
    sort_header_attributes(&mut bytes).map_err(|m| encode(m.into()))?;
    write_atomically(out, &bytes)
}

/// Every channel of the file: the beauty, the passes, Cryptomatte and spectra.
fn channels(film: &Film, info: &ImageInfo) -> Vec<Chan> {
    let space = info.colour_space;
    let convert = space.converter_adapted(info.adapt);
    let n = film.xyz.len();
    let mut out = Vec::new();
    let mut push = |name: String, values: Vec<f32>, keep_f32: bool| out.push(Chan { name, values, keep_f32 });
    let rgb = film.rgb_adapted(space, info.adapt);
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        push(name.to_string(), rgb.iter().map(|p| p[c]).collect(), false);
    }
    push("A".into(), film.alpha(info.alpha_is_coverage).collect(), false);
    for (pass, data) in &film.passes {
        let (layer, names) = pass.names();
        let k = pass.channels();
        let data: Vec<f32> = if pass.is_colour() {
            data.chunks(3)
                .flat_map(|v| convert([v[0] as f64, v[1] as f64, v[2] as f64]).map(|c| c as f32))
                .collect()
        } else {
            data.clone()
        };
        for (c, name) in names.iter().enumerate() {
            let full = if layer.is_empty() {
                name.to_string()
            } else {
                format!("{layer}.{name}")
            };
            push(full, (0..n).map(|i| data[i * k + c]).collect(), pass.keeps_f32());
        }
    }
    for (k, (layer, names)) in [("CryptoObject", &info.objects), ("CryptoMaterial", &info.materials)]
        .into_iter()
        .enumerate()
    {
        if film.ids[k].is_empty() {
            continue;
        }
        let ids: Vec<f32> = names
            .iter()
            .map(|n| cryptomatte::id_float(cryptomatte::hash(n)))
            .collect();
        for set in 0..cryptomatte::RANKS / 2 {
            for (c, ch) in ["R", "G", "B", "A"].iter().enumerate() {
                let rank = set * 2 + c / 2;
                let values = film.ids[k]
                    .iter()
                    .map(|ranks| match ranks.get(rank) {
                        Some((id, _)) if c % 2 == 0 => ids.get(*id as usize).copied().unwrap_or(0.0),
                        Some((_, cov)) => *cov,
                        None => 0.0,
                    })
                    .collect();
                push(format!("{layer}{set:02}.{ch}"), values, true);
            }
        }
    }
    if let Some((bins, data)) = &film.spectral {
        for b in 0..bins.count {
            let name = format!("S0.{}nm", format!("{:.2}", bins.centre(b)).replace('.', ","));
            push(name, (0..n).map(|i| data[i * bins.count + b]).collect(), false);
        }
    }
    out
}

/// The image: channels, windows and every attribute.
fn exr_image(film: &Film, info: &ImageInfo) -> Result<Image<Layer<AnyChannels<FlatSamples>>>, OutputError> {
    let chans = channels(film, info);
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = chans
        .into_iter()
        .map(|c| {
            let samples = if info.half && !c.keep_f32 {
                FlatSamples::F16(c.values.into_iter().map(f16::from_f32).collect())
            } else {
                FlatSamples::F32(c.values)
            };
            AnyChannel::new(c.name.as_str(), samples)
        })
        .collect();
    list.sort_by(|a, b| a.name.cmp(&b.name));
    let mut attrs = LayerAttributes {
        software_name: Some(Text::from(concat!("snell ", env!("CARGO_PKG_VERSION")))),
        layer_position: Vec2(film.origin.0 as i32, film.origin.1 as i32),
        ..LayerAttributes::default()
    };
    metadata(&mut attrs.other, film, info);
    attrs.world_to_camera = Some(info.camera.world_to_camera);
    attrs.world_to_normalized_device = Some(info.camera.world_to_ndc);
    attrs.capture_date = info.date.as_deref().map(Text::from);
    let encoding = Encoding {
        compression: info.codec.compression(),
        blocks: match info.tile {
            Some(t) => Blocks::Tiles(Vec2(t as usize, t as usize)),
            None => Blocks::ScanLines,
        },
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new(
        (film.width as usize, film.height as usize),
        attrs,
        encoding,
        AnyChannels::sort(list),
    );
    let mut image = Image::from_layer(layer);
    image.attributes.display_window = IntegerBounds::new((0, 0), (film.display.0 as usize, film.display.1 as usize));
    let c = info.colour_space.chromaticities();
    let xy = |v: [f64; 2]| Vec2(v[0] as f32, v[1] as f32);
    image.attributes.chromaticities = Some(Chromaticities {
        red: xy(c.red),
        green: xy(c.green),
        blue: xy(c.blue),
        white: xy(c.white),
    });
    Ok(image)
}

/// snell's settings and the standard attributes that describe the render.
fn metadata(other: &mut std::collections::HashMap<Text, AttributeValue>, film: &Film, info: &ImageInfo) {
    let mut put = |k: &str, v: AttributeValue| {
        other.insert(Text::from(k), v);
    };
    let text = |s: &str| AttributeValue::Text(Text::from(s));
    let s = &info.settings;
    put("snell:scene", text(info.scene.as_str()));
    put("snell:spp", AttributeValue::I32(s.spp as i32));
    put("snell:wavelengths", AttributeValue::I32(s.wavelengths as i32));
    put(
        "snell:wavelengthSampling",
        text(format!("{:?}", s.sampling).to_lowercase().as_str()),
    );
    if let Some(alpha) = info.scene_weight {
        put("snell:wavelengthSceneWeight", AttributeValue::F32(alpha as f32));
    }
    put("snell:maxDepth", AttributeValue::I32(s.max_depth as i32));
    put("snell:cutoff", AttributeValue::F32(s.cutoff));
    put("snell:seed", text(s.seed.to_string().as_str()));
    put("snell:mode", text(format!("{:?}", s.mode).to_lowercase().as_str()));
    put("snell:colourSpace", text(info.colour_space.key()));
    put("snell:adaptation", text(info.adapt.key()));
    put(
        "snell:dispersion",
        text(format!("{:?}", s.dispersion).to_lowercase().as_str()),
    );
    put(
        "snell:dispersionTolerance",
        AttributeValue::F32(s.dispersion_tolerance.to_degrees()),
    );
    put("snell:filter", text(film.filter.name()));
    put(
        "snell:pixelSampling",
        text(format!("{:?}", s.pixel_sampling).to_lowercase().as_str()),
    );
    put(
        "snell:alpha",
        text(if info.alpha_is_coverage { "coverage" } else { "opaque" }),
    );
    put("colorInteropID", text(info.colour_space.interop_id()));
    put("fov", AttributeValue::F32(info.camera.fov_degrees));
    if let Some(t) = info.render_seconds {
        put("snell:renderSeconds", AttributeValue::F32(t as f32));
    }
    if let Some(rows) = &info.checkpoint {
        put("snell:checkpoint", text(rows.as_str()));
    }
    for (k, (layer, names)) in [("CryptoObject", &info.objects), ("CryptoMaterial", &info.materials)]
        .into_iter()
        .enumerate()
    {
        if film.ids[k].is_empty() {
            continue;
        }
        let key = cryptomatte::key(layer);
        put(&format!("{key}/name"), text(layer));
        put(&format!("{key}/hash"), text("MurmurHash3_32"));
        put(&format!("{key}/conversion"), text("uint32_to_float32"));
        put(&format!("{key}/manifest"), text(cryptomatte::manifest(names).as_str()));
    }
    if film.spectral.is_some() {
        put("spectralLayoutVersion", text("1.0"));
        put("emissiveUnits", text("W.m^-2.sr^-1"));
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
