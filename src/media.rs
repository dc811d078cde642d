//! The media a ray travels through: a small stack of the transmissive materials it
//! has entered (docs/dispersion.md, "Media").
//!
//! A camera ray starts in air, an empty stack. Entering a transmissive surface pushes
//! its material, leaving it removes it. The medium the ray is in is the one of highest
//! `priority` on the stack (the last entered among equals): its index is η_i at the
//! next surface and its absorption dims the ray (Beer–Lambert). This is the nested
//! dielectrics scheme of Schmidt and Budge (2002): a surface of a medium that lies
//! inside one of higher priority is not an optical interface, so a liquid can overlap
//! the wall of its glass and an air bubble can sit in glass. With every priority
//! equal (the default) and no nesting, it is the classic Whitted rule: every interface is
//! between a solid and air.

use crate::scene::Material;

/// How many media can nest; entering a fifth forgets the outermost.
const DEPTH: usize = 4;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Media {
    ids: [u32; DEPTH],
    len: u8,
}

impl Media {
    /// Outside every object.
    pub const AIR: Media = Media {
        ids: [0; DEPTH],
        len: 0,
    };

    /// The media after entering material `m`.
    #[inline]
    pub fn with(&self, m: u32) -> Media {
        let mut out = *self;
        if out.len as usize == DEPTH {
            out.ids.copy_within(1.., 0);
            out.len -= 1;
        }
        out.ids[out.len as usize] = m;
        out.len += 1;
        out
    }

    /// The media after leaving material `m` (unchanged if `m` was not entered, as
    /// when the camera starts inside an object).
    #[inline]
    pub fn without(&self, m: u32) -> Media {
        let mut out = *self;
        if let Some(i) = out.ids[..out.len as usize].iter().rposition(|&x| x == m) {
            out.ids.copy_within(i + 1..out.len as usize, i);
            out.len -= 1;
        }
        out
    }

    /// True when the ray has entered `m` and not left it.
    #[inline]
    pub fn contains(&self, m: u32) -> bool {
        self.ids[..self.len as usize].contains(&m)
    }

    /// The medium the ray is in: highest priority, last entered among equals; None in air.
    #[inline]
    pub fn top(&self, materials: &[Material]) -> Option<u32> {
        let mut best: Option<u32> = None;
        for &m in &self.ids[..self.len as usize] {
            if best.is_none_or(|b| materials[m as usize].priority >= materials[b as usize].priority) {
                best = Some(m);
            }
        }
        best
    }
}
