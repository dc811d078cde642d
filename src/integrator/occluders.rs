//! The shadow cache: for each light and recursion depth, the opaque primitive that
//! blocked the last shadow ray cast there (Haines and Greenberg's "shadow cache",
//! IEEE CG&A 6(9), 1986). Neighbouring points are usually shadowed by the same
//! object, so testing that one primitive first settles most blocked shadow rays
//! without a walk of the tree: on the SPD lattice, where four in five shadow rays
//! are blocked, it saves a quarter of the node visits (docs/benchmarks.md).
//!
//! The answer is the walk's own (`Accel::shadow_hinted`), so the image is the same
//! to the bit with the cache or without. Each row of a render starts with an empty
//! cache, so that what a row tests, and the counts it reports, do not depend on
//! which thread traced the rows before it.

use crate::geometry::NO_PRIM;

/// Lights with a cache slot of their own; light `i` shares the slot of light
/// `i % LIGHTS`. Any hint gives the same answer, so sharing costs only misses.
const LIGHTS: usize = 16;
/// Depths with a slot of their own: the camera's hits, the first and second
/// bounce, and one slot that every deeper hit shares.
const DEPTHS: usize = 4;

/// The last opaque blocker of each light at each depth, or [`NO_PRIM`].
#[derive(Clone, Debug)]
pub struct Occluders {
    last: [u32; LIGHTS * DEPTHS],
}

impl Default for Occluders {
    fn default() -> Self {
        Occluders {
            last: [NO_PRIM; LIGHTS * DEPTHS],
        }
    }
}

impl Occluders {
    /// The slot of light `light` at recursion depth `depth` (1 at the camera's
    /// hit).
    #[inline]
    pub fn slot(light: usize, depth: u32) -> usize {
        (light % LIGHTS) * DEPTHS + (depth.clamp(1, DEPTHS as u32) - 1) as usize
    }

    /// The primitive to test first in `slot`, or [`NO_PRIM`].
    #[inline]
    pub fn hint(&self, slot: usize) -> u32 {
        self.last[slot % (LIGHTS * DEPTHS)]
    }

    /// Remember `prim` in `slot`: the opaque primitive that blocked its last shadow
    /// ray, or [`NO_PRIM`] when that ray was not blocked by one.
    #[inline]
    pub fn set(&mut self, slot: usize, prim: u32) {
        self.last[slot % (LIGHTS * DEPTHS)] = prim;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_light_and_depth_has_its_own_slot_and_deep_hits_share_one() {
        let mut seen = std::collections::HashSet::new();
        for light in 0..LIGHTS {
            for depth in 1..=DEPTHS as u32 {
                assert!(seen.insert(Occluders::slot(light, depth)));
            }
            assert_eq!(Occluders::slot(light, 9), Occluders::slot(light, DEPTHS as u32));
            assert_eq!(Occluders::slot(light + LIGHTS, 2), Occluders::slot(light, 2));
        }
        assert_eq!(seen.len(), LIGHTS * DEPTHS);
        let mut o = Occluders::default();
        o.set(Occluders::slot(3, 2), 7);
        assert_eq!(o.hint(Occluders::slot(3, 2)), 7);
        assert_eq!(o.hint(Occluders::slot(3, 1)), NO_PRIM);
    }
}
