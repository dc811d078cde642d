//! Pixel memory that is cheap to touch for the first time.
//!
//! A fresh page of memory costs a fault when it is first written, and on the virtual
//! machines we measure on a 4 KiB page's fault costs 3.6–4.0 µs: a 512×512 film's
//! 7 MiB took about 1,800 faults and 5 ms of system time in tetra's trace. A
//! [`Buffer`] of a megabyte or more is therefore an anonymous mapping advised into
//! transparent huge pages (`MADV_HUGEPAGE`, which Linux honours in its default
//! `madvise` mode), so the same memory takes a few faults of 2 MiB each, each zeroed
//! in one pass. Smaller buffers, systems without the advice, and mappings the system
//! refuses are plain vectors; the contents are the same either way.

use bytemuck::Pod;
use std::fmt;
use std::ops::{Deref, DerefMut};

/// Buffers of at least this many bytes are mapped.
const MAPPED_BYTES: usize = 1 << 20;

/// The huge page size a mapping's length is rounded up to, so that the kernel places
/// it on a huge page boundary and every part of it can be a huge page.
const HUGE_PAGE: usize = 2 << 20;

/// `len` zero-initialised values of `T`, in a vector or a mapping (module docs).
pub struct Buffer<T: Pod> {
    store: Store<T>,
    len: usize,
}

enum Store<T> {
    Heap(Vec<T>),
    Mapped(memmap2::MmapMut),
}

impl<T: Pod> Buffer<T> {
    /// `len` zeros.
    pub fn zeroed(len: usize) -> Buffer<T> {
        let bytes = len.saturating_mul(size_of::<T>());
        let store = (bytes >= MAPPED_BYTES)
            .then(|| map(bytes))
            .flatten()
            .map_or_else(|| Store::Heap(vec![T::zeroed(); len]), Store::Mapped);
        Buffer { store, len }
    }

    /// Whether the values live in a mapping advised into huge pages.
    pub fn is_mapped(&self) -> bool {
        matches!(self.store, Store::Mapped(_))
    }
}

/// An anonymous mapping of at least `bytes`, advised into huge pages; None if the
/// system refuses it.
fn map(bytes: usize) -> Option<memmap2::MmapMut> {
    let len = bytes.checked_next_multiple_of(HUGE_PAGE)?;
    let map = memmap2::MmapOptions::new().len(len).map_anon().ok()?;
    // Only advice: where the kernel declines, the pages are small, as a vector's.
    #[cfg(target_os = "linux")]
    let _ = map.advise(memmap2::Advice::HugePage);
    Some(map)
}

impl<T: Pod> Deref for Buffer<T> {
    type Target = [T];
    #[inline]
    fn deref(&self) -> &[T] {
        match &self.store {
            Store::Heap(v) => v,
            // A mapping is page-aligned, so aligned for any `T`.
            Store::Mapped(m) => bytemuck::cast_slice(&m[..self.len * size_of::<T>()]),
        }
    }
}

impl<T: Pod> DerefMut for Buffer<T> {
    #[inline]
    fn deref_mut(&mut self) -> &mut [T] {
        let len = self.len;
        match &mut self.store {
            Store::Heap(v) => v,
            Store::Mapped(m) => bytemuck::cast_slice_mut(&mut m[..len * size_of::<T>()]),
        }
    }
}

impl<T: Pod> From<Vec<T>> for Buffer<T> {
    fn from(v: Vec<T>) -> Buffer<T> {
        Buffer {
            len: v.len(),
            store: Store::Heap(v),
        }
    }
}

impl<T: Pod> Clone for Buffer<T> {
    fn clone(&self) -> Buffer<T> {
        let mut copy = Buffer::zeroed(self.len);
        copy.copy_from_slice(self);
        copy
    }
}

impl<T: Pod + fmt::Debug> fmt::Debug for Buffer<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self[..].fmt(f)
    }
}

impl<T: Pod + PartialEq> PartialEq for Buffer<T> {
    fn eq(&self, other: &Buffer<T>) -> bool {
        self[..] == other[..]
    }
}

impl<'a, T: Pod> IntoIterator for &'a Buffer<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_buffer_holds_zeros_and_what_is_written_whether_mapped_or_not() {
        // Below, at and above the mapping threshold, and lengths that are not a
        // whole number of huge pages.
        for len in [0, 1, 1000, MAPPED_BYTES / 24, MAPPED_BYTES / 24 + 1, 512 * 512, 300_001] {
            let mut b: Buffer<[f64; 3]> = Buffer::zeroed(len);
            assert_eq!(b.len(), len);
            assert_eq!(b.is_mapped(), len * 24 >= MAPPED_BYTES, "{len}");
            assert!(b.iter().all(|v| *v == [0.0; 3]));
            for (i, v) in b.iter_mut().enumerate() {
                *v = [i as f64, -(i as f64), 0.5];
            }
            let copy = b.clone();
            assert_eq!(copy, b);
            assert_eq!(copy.is_mapped(), b.is_mapped());
            assert!(copy.iter().enumerate().all(|(i, v)| *v == [i as f64, -(i as f64), 0.5]));
            assert_eq!(Buffer::from(b.to_vec()), b);
        }
    }
}
