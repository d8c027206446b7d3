//! A pool of activation buffers, reused from one pass to the next.
//!
//! A training step's tape (every layer's projections, scores and outputs: over 100 MB for a
//! batch of 128 pairs) is freed after the backward pass, and the system allocator hands
//! blocks of that size back to the kernel: every step then paid for mapping and clearing
//! fresh pages (a fifth of its time with glibc's allocator). The fused passes take their large
//! buffers here and give them back when done (the tape when it is dropped), so a run keeps
//! about one step's worth of memory instead of mapping it anew.

use std::sync::{Mutex, PoisonError};

/// Buffers shorter than this are left to the allocator, which reuses small blocks itself.
const MIN_LEN: usize = 1 << 14;

/// The most values the pool keeps (512 MiB); a buffer given back beyond it is freed.
const MAX_POOLED: usize = 1 << 27;

struct Pool {
    free: Vec<Vec<f32>>,
    /// Capacity of the free buffers, in values.
    pooled: usize,
}

static POOL: Mutex<Pool> = Mutex::new(Pool {
    free: Vec::new(),
    pooled: 0,
});

fn pool() -> std::sync::MutexGuard<'static, Pool> {
    // The pool holds no invariant a panic could break halfway.
    POOL.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A pooled buffer with room for `len` values, holding what its last user left: the smallest
/// that holds them in at most twice their size.
fn pooled(len: usize) -> Option<Vec<f32>> {
    if len >= MIN_LEN {
        let mut pool = pool();
        let best = (pool.free.iter().enumerate())
            .filter(|(_, b)| (len..=2 * len).contains(&b.capacity()))
            .min_by_key(|(_, b)| b.capacity())
            .map(|(at, _)| at);
        if let Some(at) = best {
            let buffer = pool.free.swap_remove(at);
            pool.pooled -= buffer.capacity();
            return Some(buffer);
        }
    }
    None
}

/// `len` zeros, in a pooled buffer when one fits.
pub(crate) fn zeroed(len: usize) -> Vec<f32> {
    let Some(mut buffer) = pooled(len) else {
        return vec![0f32; len];
    };
    buffer.clear();
    buffer.resize(len, 0.0);
    buffer
}

/// `len` values for a kernel that writes every one before it reads any: a pooled buffer keeps
/// what its last user left (no pass to clear it), a new one is zeros.
pub(crate) fn to_overwrite(len: usize) -> Vec<f32> {
    let Some(mut buffer) = pooled(len) else {
        return vec![0f32; len];
    };
    buffer.truncate(len);
    buffer.resize(len, 0.0);
    buffer
}

/// A copy of `values`, in a pooled buffer when one fits.
pub(crate) fn copied(values: &[f32]) -> Vec<f32> {
    let mut buffer = pooled(values.len()).unwrap_or_default();
    buffer.clear();
    buffer.extend_from_slice(values);
    buffer
}

/// Gives `buffer` back for a later [`zeroed`], [`to_overwrite`] or [`copied`] (or frees it:
/// small, or the pool is full).
pub(crate) fn recycle(buffer: Vec<f32>) {
    let capacity = buffer.capacity();
    if capacity < MIN_LEN {
        return;
    }
    let mut pool = pool();
    if pool.pooled + capacity <= MAX_POOLED {
        pool.pooled += capacity;
        pool.free.push(buffer);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recycled_buffer_comes_back_zeroed_and_the_right_length() {
        let mut buffer = zeroed(MIN_LEN * 3);
        buffer.fill(7.0);
        let address = buffer.as_ptr();
        recycle(buffer);
        // Other tests may take it first; when this one gets it back, it is clean.
        let again = zeroed(MIN_LEN * 3 - 5);
        assert_eq!(again.len(), MIN_LEN * 3 - 5);
        assert!(again.iter().all(|&v| v == 0.0));
        if again.as_ptr() == address {
            assert!(again.capacity() >= MIN_LEN * 3);
        }
        // Far larger requests never take a small buffer.
        assert_eq!(zeroed(MIN_LEN * 7).len(), MIN_LEN * 7);
        // A buffer to overwrite has the length asked for, shorter or longer than its last.
        let mut last = to_overwrite(MIN_LEN * 5);
        last.fill(3.0);
        recycle(last);
        assert_eq!(to_overwrite(MIN_LEN * 4).len(), MIN_LEN * 4);
        assert_eq!(to_overwrite(MIN_LEN * 6).len(), MIN_LEN * 6);
    }
}
