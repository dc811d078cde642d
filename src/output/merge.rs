//! `snell merge`: crops of one render (`--crop`) joined into the whole image.
//!
//! Every crop must come from the same render: the same display window, channels,
//! pixel types, compression, colour attributes and settings. Only the data window,
//! the date and the render time may differ. The crops' data windows must tile the
//! display window: no pixel twice, none missing. The pixels are copied, never
//! converted, so the merge is lossless; it is bit-identical to the whole render
//! because each pixel of a crop was computed exactly as in the whole render.

use super::OutputError;
use exr::meta::attribute::{AttributeValue, Text};
use exr::prelude::*;
use std::path::{Path, PathBuf};
use std::result::Result;

/// Attributes that may differ between the crops of one render.
const PER_CROP: [&str; 2] = ["snell:renderSeconds", "snell:checkpoint"];

#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("cannot read {}: {message}", path.display())]
    Read { path: PathBuf, message: String },
    #[error("{}: {what} differs from {}'s ({ours} against {theirs}); merge only the crops of one render", path.display(), first.display())]
    Mismatch {
        path: PathBuf,
        first: PathBuf,
        what: String,
        ours: String,
        theirs: String,
    },
    #[error("{} is a checkpoint ({progress}), not a finished crop; finish its render first", path.display())]
    Checkpoint { path: PathBuf, progress: String },
    #[error("{} and {} overlap: both hold pixel ({x}, {y})", a.display(), b.display())]
    Overlap { a: PathBuf, b: PathBuf, x: i64, y: i64 },
    #[error(
        "the crops leave pixels of the {width}x{height} image uncovered, the first at ({x}, {y}); a crop is missing"
    )]
    Gap {
        width: usize,
        height: usize,
        x: i64,
        y: i64,
    },
    #[error("{}: its data window {window} reaches outside the display window", path.display())]
    Outside { path: PathBuf, window: String },
    #[error("give at least one crop to merge")]
    Empty,
    #[error(transparent)]
    Output(#[from] OutputError),
}

type AnyImage = Image<Layer<AnyChannels<FlatSamples>>>;

fn read(path: &Path) -> Result<AnyImage, MergeError> {
    let bytes =
        crate::input::read_bytes(path, crate::input::MAX_EXR_BYTES, "an EXR crop").map_err(|e| MergeError::Read {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
    exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| MergeError::Read {
            path: path.to_owned(),
            message: e.to_string(),
        })
}

/// The attributes that must agree, as sorted (name, value) text.
fn fixed_attributes(img: &AnyImage) -> Vec<(String, String)> {
    let l = &img.layer_data;
    let mut v: Vec<(String, String)> = l
        .attributes
        .other
        .iter()
        .chain(img.attributes.other.iter())
        .filter(|(k, _)| !PER_CROP.contains(&k.to_string().as_str()))
        .map(|(k, v)| (k.to_string(), format!("{v:?}")))
        .collect();
    let mut a = l.attributes.clone();
    a.other.clear();
    a.layer_position = Vec2(0, 0);
    a.capture_date = None;
    v.push(("(standard layer attributes)".into(), format!("{a:?}")));
    v.push(("displayWindow".into(), format!("{:?}", img.attributes.display_window)));
    v.push(("chromaticities".into(), format!("{:?}", img.attributes.chromaticities)));
    v.push(("compression and blocks".into(), format!("{:?}", l.encoding)));
    let channels: Vec<String> = l
        .channel_data
        .list
        .iter()
        .map(|c| {
            format!(
                "{}:{}",
                c.name,
                match c.sample_data {
                    FlatSamples::F16(_) => "half",
                    FlatSamples::F32(_) => "float",
                    FlatSamples::U32(_) => "uint",
                }
            )
        })
        .collect();
    v.push(("channels".into(), channels.join(", ")));
    v.sort();
    v
}

/// Merge `crops` into `out`, compressing on `threads` threads.
pub fn merge(crops: &[PathBuf], out: &Path, threads: Option<usize>) -> Result<(), MergeError> {
    let first_path = crops.first().ok_or(MergeError::Empty)?;
    let images: Vec<AnyImage> = crops.iter().map(|p| read(p)).collect::<Result<_, _>>()?;
    let reference = fixed_attributes(&images[0]);
    for (img, path) in images.iter().zip(crops) {
        if let Some(AttributeValue::Text(t)) = img.layer_data.attributes.other.get(&Text::from("snell:checkpoint")) {
            return Err(MergeError::Checkpoint {
                path: path.clone(),
                progress: t.to_string(),
            });
        }
        let attrs = fixed_attributes(img);
        if attrs != reference {
            let (what, ours, theirs) = first_difference(&attrs, &reference);
            return Err(MergeError::Mismatch {
                path: path.clone(),
                first: first_path.clone(),
                what,
                ours,
                theirs,
            });
        }
    }
    let display = images[0].attributes.display_window;
    let (width, height) = (display.size.width(), display.size.height());
    // Which crop covers each pixel
    let mut owner: Vec<Option<usize>> = vec![None; width * height];
    for (k, img) in images.iter().enumerate() {
        let pos = img.layer_data.attributes.layer_position;
        let size = img.layer_data.size;
        let (x0, y0) = (
            pos.x() as i64 - display.position.x() as i64,
            pos.y() as i64 - display.position.y() as i64,
        );
        if x0 < 0 || y0 < 0 || x0 as usize + size.width() > width || y0 as usize + size.height() > height {
            return Err(MergeError::Outside {
                path: crops[k].clone(),
                window: format!("({}, {}) size {}x{}", pos.x(), pos.y(), size.width(), size.height()),
            });
        }
        for y in 0..size.height() {
            for x in 0..size.width() {
                let i = (y0 as usize + y) * width + x0 as usize + x;
                if let Some(j) = owner[i] {
                    return Err(MergeError::Overlap {
                        a: crops[j].clone(),
                        b: crops[k].clone(),
                        x: (x0 as usize + x) as i64,
                        y: (y0 as usize + y) as i64,
                    });
                }
                owner[i] = Some(k);
            }
        }
    }
    if let Some(i) = owner.iter().position(|o| o.is_none()) {
        return Err(MergeError::Gap {
            width,
            height,
            x: (i % width) as i64,
            y: (i / width) as i64,
        });
    }
    // Copy every channel's pixels into the whole image
    let template = &images[0].layer_data;
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = template
        .channel_data
        .list
        .iter()
        .enumerate()
        .map(|(c, ch)| {
            let samples = match &ch.sample_data {
                FlatSamples::F16(_) => FlatSamples::F16(gather(&images, c, width, height, &owner, |s| match s {
                    FlatSamples::F16(v) => v,
                    _ => unreachable!("the channel types were compared"),
                })),
                FlatSamples::F32(_) => FlatSamples::F32(gather(&images, c, width, height, &owner, |s| match s {
                    FlatSamples::F32(v) => v,
                    _ => unreachable!("the channel types were compared"),
                })),
                FlatSamples::U32(_) => FlatSamples::U32(gather(&images, c, width, height, &owner, |s| match s {
                    FlatSamples::U32(v) => v,
                    _ => unreachable!("the channel types were compared"),
                })),
            };
            let mut out = AnyChannel::new(ch.name.clone(), samples);
            out.quantize_linearly = ch.quantize_linearly;
            out.sampling = ch.sampling;
            out
        })
        .collect();
    let mut attrs = template.attributes.clone();
    attrs.layer_position = display.position;
    // The render time of the whole is the sum of the crops' times.
    let seconds: Option<f32> = images
        .iter()
        .map(
            |i| match i.layer_data.attributes.other.get(&Text::from("snell:renderSeconds")) {
                Some(AttributeValue::F32(s)) => Some(*s),
                _ => None,
            },
        )
        .sum();
    attrs.other.remove(&Text::from("snell:renderSeconds"));
    if let Some(s) = seconds {
        attrs
            .other
            .insert(Text::from("snell:renderSeconds"), AttributeValue::F32(s));
    }
    let layer = Layer::new((width, height), attrs, template.encoding, AnyChannels { list });
    let mut image = Image::from_layer(layer);
    image.attributes = images[0].attributes.clone();
    super::exr::encode_and_write(&image, threads, out).map_err(MergeError::Output)
}

/// One channel of the whole image, each pixel from the crop that covers it.
fn gather<T: Copy + Default>(
    images: &[AnyImage],
    channel: usize,
    width: usize,
    height: usize,
    owner: &[Option<usize>],
    values: impl Fn(&FlatSamples) -> &Vec<T>,
) -> Vec<T> {
    let mut out = vec![T::default(); width * height];
    for (k, img) in images.iter().enumerate() {
        let l = &img.layer_data;
        let pos = l.attributes.layer_position;
        let d = img.attributes.display_window.position;
        let (x0, y0) = ((pos.x() - d.x()) as usize, (pos.y() - d.y()) as usize);
        let v = values(&l.channel_data.list[channel].sample_data);
        let w = l.size.width();
        for y in 0..l.size.height() {
            for x in 0..w {
                let i = (y0 + y) * width + x0 + x;
                debug_assert_eq!(owner[i], Some(k));
                out[i] = v[y * w + x];
            }
        }
    }
    out
}

fn first_difference(a: &[(String, String)], b: &[(String, String)]) -> (String, String, String) {
    let short = |s: &str| {
        if s.chars().count() > 80 {
            format!("{}…", s.chars().take(80).collect::<String>())
        } else {
            s.to_owned()
        }
    };
    for (x, y) in a.iter().zip(b) {
        if x != y {
            if x.0 != y.0 {
                return (
                    format!("the attribute {} / {}", x.0, y.0),
                    "present".into(),
                    "absent".into(),
                );
            }
            return (x.0.clone(), short(&x.1), short(&y.1));
        }
    }
    (
        "the number of attributes".into(),
        a.len().to_string(),
        b.len().to_string(),
    )
}
