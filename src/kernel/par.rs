//! Data-parallel loops over bodies: split a bundle of per-body slices into blocks and run
//! them on the force field's thread pool. Each body's result depends on that body alone,
//! so the outcome is the same for any thread count.
// Without the `parallel` feature the splitting machinery is never exercised.
#![cfg_attr(not(feature = "parallel"), allow(dead_code))]

/// The thread pool of the force stage (rayon with the `parallel` feature).
#[cfg(feature = "parallel")]
pub(crate) type Pool = rayon::ThreadPool;

/// The thread pool of the force stage (absent without the `parallel` feature).
#[cfg(not(feature = "parallel"))]
#[derive(Debug)]
pub(crate) struct Pool;

/// Heap bytes held by a vector (its capacity).
pub(crate) fn heap_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// Bodies per block below which a loop is not split further.
pub(crate) const BODY_BLOCK: usize = 1024;

/// Bodies from which a force field uses its thread pool at all.
pub(crate) const PARALLEL_MIN_BODIES: usize = 2 * BODY_BLOCK;

/// A bundle of per-body slices that can be cut at a body index.
pub(crate) trait Split: Sized + Send {
    /// Number of bodies in the bundle.
    fn bodies(&self) -> usize;
    /// The bundle cut into bodies `..mid` and `mid..`.
    fn split(self, mid: usize) -> (Self, Self);
}

/// Runs `f(first_body, block)` over blocks of at least [`BODY_BLOCK`] bodies, on `pool`
/// if there is one, else as one block on the calling thread.
pub(crate) fn for_blocks<S: Split>(pool: Option<&Pool>, bundle: S, f: &(impl Fn(usize, S) + Sync)) {
    #[cfg(feature = "parallel")]
    if let Some(pool) = pool.filter(|_| bundle.bodies() >= 2 * BODY_BLOCK) {
        let parts = pool.current_num_threads();
        pool.install(|| split_run(0, bundle, parts, f));
        return;
    }
    let _ = pool;
    f(0, bundle);
}

#[cfg(feature = "parallel")]
fn split_run<S: Split>(first: usize, bundle: S, parts: usize, f: &(impl Fn(usize, S) + Sync)) {
    let n = bundle.bodies();
    // One part per thread: each split is a hand-off between threads, which costs.
    if n < 2 * BODY_BLOCK || parts < 2 {
        f(first, bundle);
        return;
    }
    let mid = n / 2;
    let (a, b) = bundle.split(mid);
    let (pa, pb) = (parts / 2, parts - parts / 2);
    join(
        || split_run(first, a, pa, f),
        || split_run(first + mid, b, pb, f),
    );
}

/// `a` and `b`, in parallel on the current pool with the `parallel` feature (rayon's
/// `join`), one after the other without it.
pub(crate) fn join(a: impl FnOnce() + Send, b: impl FnOnce() + Send) {
    #[cfg(feature = "parallel")]
    rayon::join(a, b);
    #[cfg(not(feature = "parallel"))]
    {
        a();
        b();
    }
}

/// Threads of `pool` (1 without one).
pub(crate) fn threads_of(pool: Option<&Pool>) -> usize {
    #[cfg(feature = "parallel")]
    if let Some(pool) = pool {
        return pool.current_num_threads();
    }
    let _ = pool;
    1
}

/// Cuts a per-body slice at `mid`; an empty slice (an unused output) stays empty on both sides.
pub(crate) fn cut<T>(s: &mut [T], mid: usize) -> (&mut [T], &mut [T]) {
    if s.is_empty() {
        (s, &mut [])
    } else {
        s.split_at_mut(mid)
    }
}

/// Runs `f` on `pool` (directly when already on one of its threads, or without a pool):
/// wrapping a whole step hands it to the pool once, so its parallel loops do not each pay a
/// cross-thread wake-up.
pub(crate) fn in_pool<R: Send>(pool: Option<&Pool>, f: impl FnOnce() -> R + Send) -> R {
    #[cfg(feature = "parallel")]
    if let Some(pool) = pool {
        return pool.install(f);
    }
    let _ = pool;
    f()
}

/// Like [`in_pool`], keeping the pool's other workers awake while `f` runs: between the
/// parallel loops of a step they poll for work instead of going to sleep, so a loop does not
/// wait for a sleeping thread to be woken (slow on virtual machines, where the wake-up of an
/// idle vCPU goes through the hypervisor). Use it around whole steps, not short calls.
pub(crate) fn in_pool_awake<R: Send>(pool: Option<&Pool>, f: impl FnOnce() -> R + Send) -> R {
    #[cfg(feature = "parallel")]
    if let Some(pool) = pool {
        use std::sync::atomic::{AtomicBool, Ordering};
        return pool.install(|| {
            let done = AtomicBool::new(false);
            let driver = rayon::current_thread_index();
            rayon::scope(|s| {
                for _ in 1..rayon::current_num_threads() {
                    s.spawn(|_| {
                        // The driver itself may pick this job up while it waits in a join:
                        // it must return at once, not poll for its own end.
                        if rayon::current_thread_index() == driver {
                            return;
                        }
                        while !done.load(Ordering::Acquire) {
                            if rayon::yield_now() != Some(rayon::Yield::Executed) {
                                std::thread::yield_now();
                            }
                        }
                    });
                }
                let r = f();
                done.store(true, Ordering::Release);
                r
            })
        });
    }
    let _ = pool;
    f()
}

/// Read-only version of [`cut`].
pub(crate) fn cut_ref<T>(s: &[T], mid: usize) -> (&[T], &[T]) {
    if s.is_empty() {
        (s, &[])
    } else {
        s.split_at(mid)
    }
}

/// A per-body slice that can be cut at a body index ([`cut`] / [`cut_ref`]).
pub(crate) trait Cut: Sized {
    /// The slice cut into `..mid` and `mid..` (an empty slice stays empty on both sides).
    fn cut_at(self, mid: usize) -> (Self, Self);
}

impl<T> Cut for &[T] {
    fn cut_at(self, mid: usize) -> (Self, Self) {
        cut_ref(self, mid)
    }
}

impl<T> Cut for &mut [T] {
    fn cut_at(self, mid: usize) -> (Self, Self) {
        cut(self, mid)
    }
}

/// Implements [`Split`] for a struct whose fields are all per-body slices, cutting each at
/// the same body; `$len` is the field that gives the number of bodies.
macro_rules! split_fields {
    ($ty:ident, $len:ident, [$($f:ident),* $(,)?]) => {
        impl $crate::kernel::par::Split for $ty<'_> {
            fn bodies(&self) -> usize {
                self.$len.len()
            }
            fn split(self, mid: usize) -> (Self, Self) {
                use $crate::kernel::par::Cut;
                $(let $f = self.$f.cut_at(mid);)*
                (Self { $($f: $f.0),* }, Self { $($f: $f.1),* })
            }
        }
    };
}
pub(crate) use split_fields;
