//! The course's `.ray` scene files (JHU 601.457), in the three dialects found in
//! course repositories (V2, V3, V4; ../shared/formats/RAY.md), read by their
//! features: `parse.rs` splits a file into directives and reads typed arguments,
//! `read.rs` reads the directives into a file's parts and shape tree, `parts.rs`
//! turns its camera, lights and materials into the scene's, and `lower.rs` the rest,
//! building each `#ray_file` once into a BVH of its own that `#ray_file_instance`
//! places (docs/scene-format.md, ".ray").

mod lower;
mod parse;
mod parts;
mod read;

pub(crate) use lower::parse;
