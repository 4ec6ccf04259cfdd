//! The thread-local tally of undecided point decisions (the soundness net).
//!
//! Generic code written for `f64` branches on point values: `x.re() < c`, `x < y`,
//! `x.is_positive()`, … On an [`Interval`](crate::Interval) such a question has one answer for
//! some points of the box and another for other points; whichever branch the program then takes
//! is right for only part of the box. Every such *undecided* question is counted here, so that a
//! caller can run a computation under [`track_decisions`] and accept its enclosure only when the
//! count is zero (see the crate documentation for the full list of what is counted).
//!
//! Two kinds of events are counted, separately, in a [`Tally`]:
//! * `branches`: point decisions (comparisons, `re()`, sign and zero tests) that are not the
//!   same for every point of the interval;
//! * `domain`: elementary functions evaluated on an interval that reaches outside their real
//!   domain (`sqrt`/`ln` of an interval with negative points, …). The `f64` function decides
//!   "NaN or a number" at each point, which is a point decision of the library itself; the
//!   interval result encloses the function where it is defined (IEEE 1788 style domain
//!   restriction), so it may be acceptable when the caller knows the excursion is an
//!   overestimation artefact. [`track_decisions`] counts both kinds.

use std::cell::Cell;

/// Counts of undecided events: `branches` (point decisions that differ across an interval)
/// and `domain` (elementary functions on intervals reaching outside their domain), see
/// [`track`] and the crate documentation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Point decisions (comparisons, `re()`, sign and zero tests) that differ across the interval.
    pub branches: usize,
    /// Elementary functions evaluated on intervals reaching outside their domain.
    pub domain: usize,
    /// Branches joined by their hull on a box that straddles the switch (sound for the
    /// values; a derivative-based form such as the mean-value form is valid across such a
    /// switch only if the function is continuous there, which the caller must know). Not
    /// part of [`Tally::total`].
    pub straddles: usize,
    /// The straddles by the nesting of the joined value's type
    /// ([`crate::Piecewise::NESTING`]; the last entry counts every deeper level). A join at
    /// the nesting of the outermost type is a kink of the computed function (continuous: the
    /// values of both branches agree at the switch); a join at a deeper level joins
    /// derivative parts, which jump at the switch, and whatever uses them as values jumps
    /// with them (a Lie derivative of a saturated command, say).
    pub straddles_by_nesting: [usize; 4],
}

impl Tally {
    /// `branches + domain`.
    pub fn total(&self) -> usize {
        self.branches + self.domain
    }

    /// Straddles joined at a nesting deeper than `outer`: where a function computed on a
    /// type of nesting `outer` may jump.
    pub fn straddles_deeper_than(&self, outer: u8) -> usize {
        let from = (usize::from(outer) + 1).min(self.straddles_by_nesting.len());
        self.straddles_by_nesting[from..].iter().sum()
    }

    fn add(&self, other: &Tally) -> Tally {
        Tally {
            branches: self.branches.saturating_add(other.branches),
            domain: self.domain.saturating_add(other.domain),
            straddles: self.straddles.saturating_add(other.straddles),
            straddles_by_nesting: std::array::from_fn(|i| {
                self.straddles_by_nesting[i].saturating_add(other.straddles_by_nesting[i])
            }),
        }
    }
}

thread_local! {
    static TALLY: Cell<Tally> = const {
        Cell::new(Tally { branches: 0, domain: 0, straddles: 0, straddles_by_nesting: [0; 4] })
    };
}

pub(crate) fn count_branch() {
    TALLY.with(|t| {
        let mut v = t.get();
        v.branches = v.branches.saturating_add(1);
        t.set(v);
    });
}

/// Records that a branch was joined by its hull on a straddling box, for a value whose type
/// has [`crate::Piecewise::NESTING`] `nesting` (see [`Tally::straddles`]);
/// [`crate::piecewise`] calls it, and so should any other sound branching written on
/// [`crate::Piecewise::side`].
pub fn note_straddle(nesting: u8) {
    TALLY.with(|t| {
        let mut v = t.get();
        v.straddles = v.straddles.saturating_add(1);
        let level = usize::from(nesting).min(v.straddles_by_nesting.len() - 1);
        v.straddles_by_nesting[level] = v.straddles_by_nesting[level].saturating_add(1);
        t.set(v);
    });
}

pub(crate) fn count_domain() {
    TALLY.with(|t| {
        let mut v = t.get();
        v.domain = v.domain.saturating_add(1);
        t.set(v);
    });
}

/// The current thread's tally since the thread started, the last [`reset_undecided`], or the
/// start of the innermost enclosing [`track`]/[`track_decisions`].
pub fn undecided_tally() -> Tally {
    TALLY.with(|t| t.get())
}

/// `undecided_tally().total()`.
pub fn undecided_count() -> usize {
    undecided_tally().total()
}

/// Sets the current thread's tally to zero. Inside a [`track`] it discards only what was counted
/// since that `track` started (the outer scopes keep their own counts).
pub fn reset_undecided() {
    TALLY.with(|t| t.set(Tally::default()));
}

/// Restores `outer + inner` when the tracked closure returns or unwinds.
struct Restore {
    outer: Tally,
}

impl Drop for Restore {
    fn drop(&mut self) {
        TALLY.with(|t| {
            let inner = t.get();
            t.set(self.outer.add(&inner));
        });
    }
}

/// Runs `f` without adding its events to the tally: for the library's own internal formulas,
/// whose intermediate domain excursions are overestimation artefacts (the exact argument is
/// inside the domain by construction).
pub(crate) fn silently<R>(f: impl FnOnce() -> R) -> R {
    let outer = TALLY.with(|t| t.get());
    let r = f();
    TALLY.with(|t| t.set(outer));
    r
}

/// Runs `f` keeping its undecided decisions but not the straddles it notes: for a function
/// that is continuously differentiable across its switches (e.g. `∫ sat`), whose hull of
/// branches encloses its values *and* its derivatives, so that a mean-value form over a box
/// across the switch stays valid. The caller vouches for that smoothness.
pub fn joined_smoothly<R>(f: impl FnOnce() -> R) -> R {
    let outer = TALLY.with(|t| t.replace(Tally::default()));
    let r = f();
    TALLY.with(|t| {
        let inner = t.get();
        t.set(outer.add(&Tally {
            straddles: 0,
            straddles_by_nesting: [0; 4],
            ..inner
        }));
    });
    r
}

/// Runs `f` and returns its result with the [`Tally`] of undecided events made inside it (on
/// this thread). Nests: an inner `track` sees only its own events, an outer one sees the inner
/// ones too. Work that `f` sends to other threads is not seen (the tally is thread-local).
pub fn track<R>(f: impl FnOnce() -> R) -> (R, Tally) {
    let outer = TALLY.with(|t| t.replace(Tally::default()));
    let guard = Restore { outer };
    let r = f();
    let inner = undecided_tally();
    drop(guard);
    (r, inner)
}

/// Runs `f` and returns its result with the number of undecided events (branch decisions and
/// domain excursions, [`Tally::total`]) made inside it on this thread. Nests like [`track`].
///
/// An interval result computed by `f` is a sound enclosure of what the `f64` program computes
/// at every point of the input box only when this count is zero.
pub fn track_decisions<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let (r, t) = track(f);
    (r, t.total())
}
