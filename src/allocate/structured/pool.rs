//! The method's vectors, kept between solves on the same thread.
//!
//! One solve of the structured method needs some fifty vectors, each
//! sized once for its program. A [`Buf`] takes its vector from a
//! per-thread free list and gives it back when dropped, so a thread that
//! solves one grasp after another (a control loop, a batch worker, a
//! planner scoring candidates) allocates only while its programs grow.
//! Measured with callgrind on the allocator bench's grasps (instructions
//! per `allocate`, which are repeatable where this machine's times are
//! not): 3.9 % fewer at three contacts on the screw path, 2.5 % at eight
//! on the general path. The vectors of the iterations (the directions,
//! the Newton solve's scratch, the residuals: some thirty) are kept as one
//! [`Workspace`] instead, taken with one thread-local access and then
//! only cleared and resized: a further 2.0 % at three contacts and 0.9 %
//! at four. What a thread keeps is bounded: at most [`KEPT`] vectors of
//! each element type and one workspace of each kind, no vector larger
//! than [`LARGEST`] bytes.

use std::cell::RefCell;
use std::ops::{Deref, DerefMut};
use std::thread::LocalKey;

/// A workspace of several vectors, kept between solves on a thread as one
/// piece ([`Kept`]): taking it is one thread-local access, and each of its
/// vectors is then only cleared and resized.
pub(crate) trait Workspace: Default + 'static {
    /// The largest capacity of its vectors, in bytes.
    fn largest(&self) -> usize;

    /// This type's per-thread home.
    fn home() -> &'static LocalKey<RefCell<Option<Self>>>;
}

/// A [`Workspace`] taken from its thread's home (or made, on a thread that
/// has none or is using it already), given back on drop unless one of its
/// vectors grew past [`LARGEST`] (or the home holds a larger one).
pub(crate) struct Kept<W: Workspace>(W);

impl<W: Workspace> Kept<W> {
    /// This thread's workspace, or a new one.
    pub(crate) fn take() -> Kept<W> {
        let w = W::home()
            .try_with(|h| h.try_borrow_mut().ok()?.take())
            .ok()
            .flatten()
            .unwrap_or_default();
        Kept(w)
    }
}

impl<W: Workspace> Drop for Kept<W> {
    fn drop(&mut self) {
        // An empty workspace (vectors without storage) is left behind.
        let w = std::mem::take(&mut self.0);
        if w.largest() > LARGEST {
            return;
        }
        // Of two in use at once (a solve within a solve), the thread keeps
        // the larger.
        let _ = W::home().try_with(|h| {
            if let Ok(mut h) = h.try_borrow_mut()
                && h.as_ref().is_none_or(|old| old.largest() < w.largest())
            {
                *h = Some(w);
            }
        });
    }
}

impl<W: Workspace> Deref for Kept<W> {
    type Target = W;
    fn deref(&self) -> &W {
        &self.0
    }
}

impl<W: Workspace> DerefMut for Kept<W> {
    fn deref_mut(&mut self) -> &mut W {
        &mut self.0
    }
}

/// `v` cleared and refilled with `n` copies of `value`, its storage kept.
pub(crate) fn refill<T: Copy>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    v.resize(n, value);
}

/// The capacity of `v` in bytes.
pub(crate) fn bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// Vectors kept per element type and thread.
const KEPT: usize = 64;

/// Vectors larger than this (in bytes of capacity, 256 KiB: a program of
/// a few thousand contacts) are freed, not kept, so that what a thread
/// keeps stays a few megabytes whatever it solved.
const LARGEST: usize = 1 << 18;

/// An element type with its own per-thread free list.
pub(crate) trait Pooled: Copy + 'static {
    /// This type's free list.
    fn free_list() -> &'static LocalKey<RefCell<Vec<Vec<Self>>>>;
}

/// Gives each listed element type its own per-thread free list.
macro_rules! pooled {
    ($($list:ident: $t:ty),* $(,)?) => {$(
        thread_local! {
            static $list: std::cell::RefCell<Vec<Vec<$t>>> =
                const { std::cell::RefCell::new(Vec::new()) };
        }
        impl $crate::allocate::structured::pool::Pooled for $t {
            fn free_list() -> &'static std::thread::LocalKey<std::cell::RefCell<Vec<Vec<Self>>>> {
                &$list
            }
        }
    )*};
}
pub(super) use pooled;

pooled!(
    REALS: crate::math::Real,
    LANE_VECS: super::cones::Lane,
    RANK1S: super::cones::Rank1,
    PREPAREDS: super::cones::Prepared,
    CHUNKS: super::cones::Chunk,
    INDICES: usize,
);

/// A vector from the free list, returned to it on drop.
#[derive(Debug)]
pub(crate) struct Buf<T: Pooled>(Vec<T>);

impl<T: Pooled> Buf<T> {
    /// An empty vector (with whatever capacity the free list had).
    pub(crate) fn empty() -> Buf<T> {
        let mut v = T::free_list()
            .try_with(|list| list.try_borrow_mut().ok()?.pop())
            .ok()
            .flatten()
            .unwrap_or_default();
        v.clear();
        Buf(v)
    }

    /// `n` copies of `value`.
    pub(crate) fn filled(n: usize, value: T) -> Buf<T> {
        let mut b = Buf::empty();
        b.0.resize(n, value);
        b
    }

    /// A copy of `values`.
    pub(crate) fn copied(values: &[T]) -> Buf<T> {
        let mut b = Buf::empty();
        b.0.extend_from_slice(values);
        b
    }
}

impl<T: Pooled> Drop for Buf<T> {
    fn drop(&mut self) {
        let v = std::mem::take(&mut self.0);
        if v.capacity() == 0 || bytes(&v) > LARGEST {
            return;
        }
        // A thread being torn down has no list left: the vector is freed.
        let _ = T::free_list().try_with(|list| {
            if let Ok(mut list) = list.try_borrow_mut()
                && list.len() < KEPT
            {
                list.push(v);
            }
        });
    }
}

impl<T: Pooled> Deref for Buf<T> {
    type Target = Vec<T>;
    fn deref(&self) -> &Vec<T> {
        &self.0
    }
}

impl<T: Pooled> DerefMut for Buf<T> {
    fn deref_mut(&mut self) -> &mut Vec<T> {
        &mut self.0
    }
}

impl<'b, T: Pooled> IntoIterator for &'b Buf<T> {
    type Item = &'b T;
    type IntoIter = std::slice::Iter<'b, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl<'b, T: Pooled> IntoIterator for &'b mut Buf<T> {
    type Item = &'b mut T;
    type IntoIter = std::slice::IterMut<'b, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter_mut()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Two {
        a: Vec<u64>,
        b: Vec<u64>,
    }

    thread_local! {
        static TWO: RefCell<Option<Two>> = const { RefCell::new(None) };
    }

    impl Workspace for Two {
        fn largest(&self) -> usize {
            bytes(&self.a).max(bytes(&self.b))
        }
        fn home() -> &'static LocalKey<RefCell<Option<Two>>> {
            &TWO
        }
    }

    /// A workspace given back is the next one taken, storage and all; one
    /// taken while the thread's is in use starts empty, and given back
    /// first does not displace the larger; one grown past LARGEST is freed.
    #[test]
    fn a_workspace_is_kept_whole() {
        let mut w = Kept::<Two>::take();
        refill(&mut w.a, 10, 1);
        refill(&mut w.b, 20, 2);
        let (a, b) = (w.a.as_ptr(), w.b.as_ptr());
        {
            let other = Kept::<Two>::take();
            assert_eq!(other.a.capacity() + other.b.capacity(), 0);
        }
        drop(w);
        let mut again = Kept::<Two>::take();
        assert_eq!((again.a.as_ptr(), again.b.as_ptr()), (a, b));
        refill(&mut again.a, 3, 7);
        assert_eq!(again.a, [7, 7, 7]);
        refill(&mut again.b, LARGEST / 8 + 1, 0);
        drop(again);
        let fresh = Kept::<Two>::take();
        assert_eq!(fresh.a.capacity() + fresh.b.capacity(), 0);
    }

    /// A dropped vector's storage is the next one's, cleared and refilled;
    /// the list never holds more than it may.
    #[test]
    fn a_dropped_vector_is_reused_cleared() {
        let first = Buf::<usize>::filled(100, 7);
        let storage = first.as_ptr();
        drop(first);
        let second = Buf::<usize>::filled(50, 1);
        assert_eq!(second.as_ptr(), storage);
        assert!(second.iter().all(|&v| v == 1) && second.len() == 50);
        let many: Vec<Buf<usize>> = (0..2 * KEPT).map(|_| Buf::filled(3, 0)).collect();
        drop(many);
        let kept = usize::free_list().with(|l| l.borrow().len());
        assert!(kept <= KEPT, "{kept}");
        let huge = Buf::<usize>::filled(LARGEST / std::mem::size_of::<usize>() + 1, 0);
        let storage = huge.as_ptr();
        drop(huge);
        let after = usize::free_list().with(|l| l.borrow().iter().any(|v| v.as_ptr() == storage));
        assert!(!after, "a vector past LARGEST is freed");
    }
}
