//! Working memory handed out to parallel jobs and taken back when each job ends, so that a run
//! makes one per thread at a time rather than one per job.
//!
//! rayon's `for_each_init` calls its `init` once per job it splits off, which on a run of
//! millions of facets is dozens of times; a fresh scratch per job would grow its buffers from
//! nothing each time.

use std::ops::{Deref, DerefMut};
use std::sync::Mutex;

/// Values of `T` not in use, and how many were ever made.
pub(crate) struct Pool<T> {
    free: Mutex<Vec<T>>,
    made: std::sync::atomic::AtomicUsize,
}

/// A value lent by a [`Pool`]; it goes back when dropped.
pub(crate) struct Lease<'p, T> {
    pool: &'p Pool<T>,
    value: Option<T>,
}

impl<T> Pool<T> {
    pub(crate) fn new() -> Pool<T> {
        Pool {
            free: Mutex::new(Vec::new()),
            made: Default::default(),
        }
    }

    /// A value not in use, made by `make` when there is none.
    pub(crate) fn lease(&self, make: impl FnOnce() -> T) -> Lease<'_, T> {
        let free = self.free.lock().expect("no panics while held").pop();
        let value = free.unwrap_or_else(|| {
            self.made.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            make()
        });
        Lease {
            pool: self,
            value: Some(value),
        }
    }

    /// How many values the pool has made.
    #[cfg(test)]
    pub(crate) fn made(&self) -> usize {
        self.made.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl<T> Deref for Lease<'_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        self.value.as_ref().expect("held until dropped")
    }
}

impl<T> DerefMut for Lease<'_, T> {
    fn deref_mut(&mut self) -> &mut T {
        self.value.as_mut().expect("held until dropped")
    }
}

impl<T> Drop for Lease<'_, T> {
    fn drop(&mut self) {
        if let (Some(v), Ok(mut free)) = (self.value.take(), self.pool.free.lock()) {
            free.push(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn a_parallel_run_makes_at_most_one_value_per_thread() {
        let threads = 3;
        let pool: Pool<Vec<u32>> = Pool::new();
        let sum: u32 = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                (0..200_000u32)
                    .into_par_iter()
                    .with_min_len(64)
                    .map_init(
                        || pool.lease(|| vec![0; 16]),
                        |v, i| {
                            v[(i % 16) as usize] += 1;
                            i % 7
                        },
                    )
                    .sum()
            });
        assert_eq!(sum, (0..200_000).map(|i| i % 7).sum::<u32>());
        let made = pool.made();
        assert!((1..=threads).contains(&made), "made {made}");
        // Every use went to one of those values, and all of them came back.
        let back = pool.free.lock().unwrap();
        assert_eq!(back.len(), made);
        let uses: u32 = back.iter().flatten().sum();
        assert_eq!(uses, 200_000);
    }

    #[test]
    fn a_lease_returns_its_value_when_dropped() {
        let pool = Pool::new();
        {
            let mut a = pool.lease(|| vec![1u8]);
            a.push(2);
        }
        let b = pool.lease(|| unreachable!("the first value is free again"));
        assert_eq!(*b, vec![1, 2]);
        assert_eq!(pool.made(), 1);
    }
}
