//! The re-check of a certificate's leaves (tiling, claims) and the face check.

use super::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Why a set of leaves is not a valid certificate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeafCheck {
    /// Leaves re-evaluated.
    pub leaves: usize,
    /// The first problem found, or `None` when every claim holds.
    pub problem: Option<String>,
}

/// Why `leaves` are not exactly the leaves of a bisection tree of `root` of depth at most
/// `max_depth` (`None` when they are), whatever rule chose the split directions.
///
/// The tree is rebuilt top-down: a node equal to a leaf is that leaf (and must contain no
/// other); any other node must be bisected along a direction whose midpoint separates
/// every leaf inside it (each lies in one half), and the halves are rebuilt in turn. When
/// the leaves come from a tree, any separating direction works (restricting that tree to
/// a half gives a tree of the half with the same leaves), so the greedy choice is exact.
pub fn tiling_problem(root: ScaledBox, max_depth: usize, leaves: &[Leaf]) -> Option<String> {
    let mut stack: Vec<(ScaledBox, Vec<usize>, usize)> =
        vec![(root, (0..leaves.len()).collect(), 0)];
    let mut used = 0;
    while let Some((b, inside, d)) = stack.pop() {
        if let Some(&k) = inside.iter().find(|&&k| leaves[k].scaled == b) {
            if inside.len() > 1 {
                return Some(format!(
                    "leaf {:?} overlaps {} other leaves",
                    leaves[k].scaled,
                    inside.len() - 1
                ));
            }
            used += 1;
            continue;
        }
        if inside.is_empty() {
            return Some(format!("no leaf covers the box {b:?}"));
        }
        if d >= max_depth {
            return Some(format!(
                "the box {b:?} at the depth limit is not a leaf ({} leaves inside)",
                inside.len()
            ));
        }
        let separates = |i: usize| {
            let m = 0.5 * (b.lo[i] + b.hi[i]);
            b.hi[i] > b.lo[i]
                && inside
                    .iter()
                    .all(|&k| leaves[k].scaled.hi[i] <= m || leaves[k].scaled.lo[i] >= m)
        };
        let Some(i) = (0..5).find(|&i| separates(i)) else {
            return Some(format!(
                "the {} leaves inside {b:?} are not a bisection of it",
                inside.len()
            ));
        };
        let m = 0.5 * (b.lo[i] + b.hi[i]);
        let [lower, upper] = b.split(i);
        let (below, above): (Vec<usize>, Vec<usize>) = inside
            .into_iter()
            .partition(|&k| leaves[k].scaled.hi[i] <= m);
        stack.push((lower, below, d + 1));
        stack.push((upper, above, d + 1));
    }
    (used != leaves.len()).then(|| {
        format!(
            "{} of {} leaves are not boxes of the bisection tree",
            leaves.len() - used,
            leaves.len()
        )
    })
}

/// Re-checks `leaves` independently of the run that made them: they must be exactly the
/// leaves of a bisection tree of `root` (rebuilt from the leaves alone, see
/// [`tiling_problem`], so that they tile the box without overlap), and every outside or
/// proven leaf must be outside or proven again when its enclosure is recomputed by
/// `enclose`. A leaf claimed outside is first tried with `outside` (W's own enclosure,
/// [`CertifyProblem::w_outside_shell`]): where that shows W outside the shell the claim
/// holds whatever Ẇ does, and the whole enclosure is computed only where it does not. A
/// certificate (no failed or open leaf) is valid only if this finds no problem.
pub fn check_leaves(
    root: ScaledBox,
    s: &BnbSettings,
    leaves: &[Leaf],
    outside: &(dyn Fn(&ScaledBox) -> bool + Sync),
    enclose: &(dyn Fn(&ScaledBox) -> BoxEnclosure + Sync),
) -> LeafCheck {
    if let Some(problem) = tiling_problem(root, s.max_depth, leaves) {
        return LeafCheck {
            leaves: leaves.len(),
            problem: Some(problem),
        };
    }
    let problem = leaves
        .par_iter()
        .enumerate()
        .filter(|(_, l)| matches!(l.kind, LeafKind::Outside | LeafKind::Proven))
        .filter_map(|(k, l)| {
            if l.kind == LeafKind::Outside && outside(&l.scaled) {
                return None;
            }
            let e = enclose(&l.scaled);
            let again = classify(&e, s);
            (again != Some(l.kind)).then(|| {
                (
                    k,
                    format!(
                        "leaf {:?} claims {:?} but re-evaluates to W2 {:?}, W2dot {:?} (undecided {})",
                        l.scaled, l.kind, e.w2, e.w2_dot, e.undecided
                    ),
                )
            })
        })
        // The first problem in the leaves' order, whatever the threads' order.
        .min_by_key(|(k, _)| *k)
        .map(|(_, why)| why);
    LeafCheck {
        leaves: leaves.len(),
        problem,
    }
}

/// The check that the sublevel set `{W₂ ≤ c₂}` lies inside the box: `W₂ > c₂` proven on
/// every face (faces bisected like boxes, up to the depth limit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaceCheck {
    /// Every face proven.
    pub proven: bool,
    /// Boxes evaluated on the faces.
    pub boxes: usize,
    /// The first face box where `W₂ > c₂` could not be shown, with its W₂ enclosure.
    pub failed: Option<(ScaledBox, [f64; 2])>,
}

/// [`FaceCheck`] of `root` (every free direction, both sides).
pub fn check_faces(
    root: ScaledBox,
    half: &[f64; 5],
    s: &BnbSettings,
    enclose: &(dyn Fn(&ScaledBox) -> BoxEnclosure + Sync),
) -> FaceCheck {
    let mut boxes = 0;
    let mut pending: Vec<(ScaledBox, usize)> = Vec::new();
    for i in (0..5).filter(|&i| half[i] > 0.0) {
        for side in [root.lo[i], root.hi[i]] {
            let mut f = root;
            f.lo[i] = side;
            f.hi[i] = side;
            pending.push((f, 0));
        }
    }
    while !pending.is_empty() {
        if boxes + pending.len() > s.max_boxes {
            let (b, _) = pending[0];
            return FaceCheck {
                proven: false,
                boxes,
                failed: Some((b, [f64::NEG_INFINITY, f64::INFINITY])),
            };
        }
        boxes += pending.len();
        let evaluated = evaluate_generation(&pending, enclose);
        let mut next = Vec::new();
        for (b, d, e) in evaluated {
            if e.undecided == 0 && e.w2[0] > s.c2 {
                continue;
            }
            if d >= s.max_depth {
                return FaceCheck {
                    proven: false,
                    boxes,
                    failed: Some((b, e.w2)),
                };
            }
            next.extend(b.split(split_direction(&b, &e, s)).map(|c| (c, d + 1)));
        }
        pending = next;
    }
    FaceCheck {
        proven: true,
        boxes,
        failed: None,
    }
}
