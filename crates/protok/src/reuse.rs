//! The working buffers a [`Device`](crate::Device) keeps from one draw to the next.
//!
//! A draw's large buffers (its shaded vertices, its set-up primitives) were allocated and
//! freed by every draw. The allocator hands pages that large back to the system, so the
//! next draw faulted fresh zeroed pages in again: 7% of the `tris` workload's time went to
//! the kernel clearing them. The device now keeps the emptied buffers of recent draws, one
//! per type, and the next draw with the same vertex and varying types takes them back.
//!
//! Memory is bounded: at most [`KEEP_SLOTS`] buffers and [`KEEP_BYTES`] bytes of capacity
//! are kept; past that the oldest are freed. [`Device::release_buffers`](crate::Device::release_buffers)
//! frees them all.

use std::any::Any;
use std::sync::{Mutex, MutexGuard};

/// At most this many buffers are kept.
pub const KEEP_SLOTS: usize = 16;
/// At most this many bytes of buffer capacity are kept.
pub const KEEP_BYTES: usize = 256 << 20;

/// One kept buffer and the bytes of capacity it holds.
struct Slot {
    value: Box<dyn Any + Send>,
    bytes: usize,
}

/// Emptied buffers by type, oldest first.
#[derive(Default)]
pub(crate) struct BufferCache {
    slots: Mutex<Vec<Slot>>,
}

impl BufferCache {
    /// The kept buffers (a panic elsewhere while they were locked leaves them usable).
    fn slots(&self) -> MutexGuard<'_, Vec<Slot>> {
        self.slots.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A kept buffer of type `T`, or a new (empty) one.
    pub(crate) fn take<T: Any + Send + Default>(&self) -> T {
        let mut slots = self.slots();
        let Some(i) = position_of::<T>(&slots) else {
            return T::default();
        };
        let slot = slots.remove(i);
        drop(slots);
        slot.value.downcast::<T>().map(|b| *b).unwrap_or_default()
    }

    /// Keeps `value`, which holds `bytes` of capacity, for a later [`take`](Self::take).
    /// A buffer of the same type already kept (by a draw on another thread) is replaced;
    /// the oldest buffers are freed past [`KEEP_SLOTS`] or [`KEEP_BYTES`].
    pub(crate) fn put<T: Any + Send>(&self, value: T, bytes: usize) {
        if bytes == 0 || bytes > KEEP_BYTES {
            return;
        }
        let mut freed = Vec::new();
        let mut slots = self.slots();
        if let Some(i) = position_of::<T>(&slots) {
            freed.push(slots.remove(i));
        }
        slots.push(Slot {
            value: Box::new(value),
            bytes,
        });
        let mut total: usize = slots.iter().map(|s| s.bytes).sum();
        while slots.len() > KEEP_SLOTS || total > KEEP_BYTES {
            let s = slots.remove(0);
            total -= s.bytes;
            freed.push(s);
        }
        // The freed buffers are dropped after the lock is released.
        drop(slots);
        drop(freed);
    }

    /// [`put`](Self::put) of a vector, emptied first, with its capacity as its bytes.
    pub(crate) fn put_vec<T: Any + Send>(&self, mut v: Vec<T>) {
        v.clear();
        let bytes = capacity_bytes(&v);
        self.put(v, bytes);
    }

    /// Frees every kept buffer.
    pub(crate) fn clear(&self) {
        let freed = std::mem::take(&mut *self.slots());
        drop(freed);
    }

    /// Bytes of capacity kept.
    pub(crate) fn bytes(&self) -> usize {
        self.slots().iter().map(|s| s.bytes).sum()
    }
}

/// Where the kept buffer of type `T` is.
fn position_of<T: Any>(slots: &[Slot]) -> Option<usize> {
    slots.iter().position(|s| s.value.is::<T>())
}

/// Bytes of capacity of a vector.
pub(crate) fn capacity_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_buffer_comes_back_with_its_capacity_and_only_for_its_type() {
        let c = BufferCache::default();
        let mut v: Vec<u64> = Vec::with_capacity(1000);
        v.push(7);
        v.clear();
        let ptr = v.as_ptr();
        c.put(v, 8000);
        // Another type gets a new buffer.
        let w: Vec<u32> = c.take();
        assert_eq!(w.capacity(), 0);
        let back: Vec<u64> = c.take();
        assert_eq!(back.as_ptr(), ptr);
        assert!(back.capacity() >= 1000);
        // Taken: the next take is a new one.
        let again: Vec<u64> = c.take();
        assert_eq!(again.capacity(), 0);
        assert_eq!(c.bytes(), 0);
    }

    #[test]
    fn memory_is_bounded_by_slots_and_bytes_oldest_first() {
        let c = BufferCache::default();
        // Distinct types: arrays of different lengths.
        c.put(vec![[0u8; 1]; 1], KEEP_BYTES / 2);
        c.put(vec![[0u8; 2]; 1], KEEP_BYTES / 2);
        c.put(vec![[0u8; 3]; 1], KEEP_BYTES / 2);
        // The oldest went.
        assert_eq!(c.bytes(), KEEP_BYTES);
        assert!(c.take::<Vec<[u8; 1]>>().is_empty());
        assert_eq!(c.take::<Vec<[u8; 2]>>().len(), 1);
        // Too large to keep at all, and empty buffers are not kept.
        c.put(vec![0u16; 1], KEEP_BYTES + 1);
        c.put(Vec::<u8>::new(), 0);
        assert_eq!(c.bytes(), KEEP_BYTES / 2);
        c.clear();
        assert_eq!(c.bytes(), 0);
        // The slot count bound.
        macro_rules! put_n {
            ($($n:literal)*) => { $( c.put(vec![[0u16; $n]; 1], 1); )* };
        }
        put_n!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20);
        assert_eq!(c.bytes(), KEEP_SLOTS);
        assert!(c.take::<Vec<[u16; 4]>>().is_empty());
        assert_eq!(c.take::<Vec<[u16; 5]>>().len(), 1);
    }
}
