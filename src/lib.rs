//! snell: a spectral Whitted-style recursive ray tracer.
//!
//! The data flows one way, one module per step:
//! scene file ([`scene`]) → acceleration structure ([`accel`], over [`geometry`]) →
//! camera rays and wavelength packets ([`render`], [`spectrum`], [`sampler`]) → the
//! shading recursion ([`integrator`], [`optics`]) → [`film`] → image files
//! ([`output`], through [`colour`]). [`settings`] checks every number first; [`cli`]
//! is the command line.
#![forbid(unsafe_code)]

pub mod accel;
pub mod budget;
pub mod cli;
pub mod colour;
pub mod farm;
pub mod film;
pub mod fuzzing;
pub mod generate;
pub mod geometry;
pub mod input;
pub mod integrator;
pub mod interrupt;
pub mod ior;
pub mod media;
pub mod optics;
pub mod options;
pub mod output;
pub mod pov;
pub mod probe;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod settings;
pub mod spectrum;
pub mod stats;
pub mod texture;
pub mod workers;
