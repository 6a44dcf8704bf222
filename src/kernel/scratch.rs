//! The operator's pool of scratch buffers: one lock-free slot for the common case of one
//! product at a time, a mutex-guarded overflow list for concurrent products, and the
//! per-worker regions a parallel batch carves out of one pooled buffer.

use crate::error::{Error, Result};
use num_complex::Complex64;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::Mutex;

type C = Complex64;

/// The base of a scratch buffer shared by the tasks of a parallel batch, each of which uses
/// its own region (see `batch.rs`).
pub(crate) struct Regions(*mut C);

// SAFETY: the pointer is only used to form disjoint regions, one per rayon worker (see the
// SAFETY comment in `batch.rs`).
unsafe impl Sync for Regions {}
unsafe impl Send for Regions {}

impl Regions {
    /// The regions of the buffer starting at `base`.
    pub(crate) fn new(base: *mut C) -> Self {
        Self(base)
    }

    /// The pointer to entry `offset`.
    pub(crate) fn at(&self, offset: usize) -> *mut C {
        self.0.wrapping_add(offset)
    }
}

/// A cache of scratch buffers: one lock-free slot (the common case of one product at a
/// time costs two atomic swaps) and a mutex-guarded overflow list for concurrent products.
///
/// Buffers travel as `Box<Vec<C>>`: the box is the thin pointer the atomic slot needs, and
/// keeping it boxed in the overflow list means moving a buffer never allocates.
#[allow(clippy::vec_box, clippy::box_collection)]
pub(crate) struct ScratchCache {
    slot: AtomicPtr<Vec<C>>,
    spare: Mutex<Vec<Box<Vec<C>>>>,
}

#[allow(clippy::box_collection)]
impl ScratchCache {
    pub(crate) fn new() -> Self {
        Self {
            slot: AtomicPtr::new(std::ptr::null_mut()),
            spare: Mutex::new(Vec::new()),
        }
    }

    /// A buffer of at least `len` entries (a pooled one, grown if it is shorter), or
    /// [`Error::TooLarge`] if it cannot be grown (the pooled buffer is kept).
    pub(crate) fn take(&self, len: usize) -> Result<Box<Vec<C>>> {
        let p = self.slot.swap(std::ptr::null_mut(), Ordering::Acquire);
        let mut s = if p.is_null() {
            let spare = self.spare.lock().unwrap_or_else(|e| e.into_inner()).pop();
            spare.unwrap_or_else(|| Box::new(Vec::new()))
        } else {
            // SAFETY: a non-null slot pointer always comes from `Box::into_raw` in `give`, and
            // the swap transferred its unique ownership to this thread.
            unsafe { Box::from_raw(p) }
        };
        if s.len() < len {
            if s.try_reserve_exact(len - s.len()).is_err() {
                self.give(s);
                return Err(Error::TooLarge {
                    what: "the product's scratch",
                    bytes: crate::alloc::bytes_of::<C>(len as u128),
                    hint: "",
                });
            }
            s.resize(len, C::new(0.0, 0.0));
        }
        Ok(s)
    }

    /// Return a buffer to the pool (the slot if it is free, else the overflow list).
    pub(crate) fn give(&self, s: Box<Vec<C>>) {
        let p = Box::into_raw(s);
        let published = self
            .slot
            .compare_exchange(
                std::ptr::null_mut(),
                p,
                Ordering::Release,
                Ordering::Relaxed,
            )
            .is_ok();
        if !published {
            // SAFETY: `p` came from `Box::into_raw` just above and was not published (the
            // exchange failed, so the slot still holds another buffer).
            let s = unsafe { Box::from_raw(p) };
            self.spare.lock().unwrap_or_else(|e| e.into_inner()).push(s);
        }
    }
}

impl Drop for ScratchCache {
    fn drop(&mut self) {
        let p = *self.slot.get_mut();
        if !p.is_null() {
            // SAFETY: as in `take`; `&mut self` means no other thread can see the slot.
            drop(unsafe { Box::from_raw(p) });
        }
    }
}
