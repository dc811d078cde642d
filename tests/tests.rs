//! snell's integration tests: one binary, one module per concern.

mod area_lights; // sphere-light penumbra against the unoccluded fraction, a square light against quadrature, threads
mod bad_input; // the bad-input corpus of tests/bad/cases.toml: exit 2, the message, no panic, nothing left behind
mod cli; // every example scene renders; bad scene files are rejected cleanly; determinism
mod colour; // unclamped RGB emitters and absorption, the scene wavelength density, its determinism
mod common; // shared helpers: scenes from text, renders, the CLI binary, an icosphere
mod dispersion; // Abbe form, F/C lines, prism deviation, slab energy, TIR in a packet, adaptive convergence, media, Beer–Lambert
mod docs; // every TOML snippet in docs/scene-format.md parses
mod farm; // tile plans; renders on a private single-node Slurm merged bit-identical, a cancelled tile resumed, a broken tile refused
mod fuzz_replay; // every fuzz corpus input and past crash through snell::fuzzing, no panic
mod kernel; // the BVH kernel against a brute-force f64 reference at scales 1e-6 to 1e9, any hits, degenerate rays
mod lanes; // 4, 8 and 16 lanes give the 32-lane bits: every example scene, both modes, every dispersion strategy
mod nff; // NFF entities and errors, cones, concave polygons, exact SPD statistics, the SPD scenes
mod optics;
mod passes; // data passes against analytic spheres, Cryptomatte coverage, crops that merge bit-identical, bad merges, checkpoints
// Snell's law per wavelength, total internal reflection, Fresnel
mod ray_scenes; // .ray: every directive, three dialects alike, order warnings, instances, the course CLI, the shared scenes
mod recursion; // cutoff ray counts, analytic radiance, invisible objects, transmissive shadows
mod reliability; // signals during a render and a write, the depth limit, nested media, the ray-tree warning, --help
mod shapes; // intersections per shape and seeded re-intersection from spawned rays
mod solids; // boxes, cylinders, cones, tori, CSG: analytic hits, an f64 reference, grazing and tangent tori, spawned rays
mod spectra; // CMF normalisation, RGB upsampling, illuminants, blackbodies, glass catalogue
mod stability; // the named hard-case suite of docs/stability.md: scales, grazing angles, far objects, critical angles, validation
mod textures; // bilinear lookups, checkers, sRGB decoding, texel spectra as RGB reflectances
mod watertight; // 100,000 rays at the vertices and edges of a closed mesh never leak
