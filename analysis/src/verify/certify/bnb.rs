//! The branch and bound over a shell: generations of boxes, classification, splits.

use super::*;
use crate::error::AnalysisError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Settings of the branch and bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BnbSettings {
    /// Inner level of the shell: `W₂ < c₁` is excluded (Ẇ₂ → 0 at the equilibrium).
    pub c1: f64,
    /// Outer level of the shell.
    pub c2: f64,
    /// Boxes evaluated at most.
    pub max_boxes: usize,
    /// Bisections of one box at most.
    pub max_depth: usize,
    /// Wall time at most, s (checked between generations of boxes; `None`: no limit).
    #[serde(default)]
    pub max_seconds: Option<f64>,
}

impl BnbSettings {
    /// Checks the levels and the budget, naming the first bad one.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |name: &str, value: f64, reason: &str| {
            Err(AnalysisError::invalid_input(name, value, reason))
        };
        if !(self.c1.is_finite() && self.c1 >= 0.0) {
            return bad("c1", self.c1, "must be finite and at least 0");
        }
        if !(self.c2.is_finite() && self.c2 > self.c1) {
            return bad("c2", self.c2, "must be finite and above c1");
        }
        if self.max_boxes == 0 {
            return bad("max boxes", 0.0, "must be at least 1");
        }
        if let Some(t) = self.max_seconds {
            if !(t.is_finite() && t > 0.0) {
                return bad("max seconds", t, "must be finite and positive");
            }
        }
        if self.max_depth > 200 {
            return bad("max depth", self.max_depth as f64, "must be at most 200");
        }
        Ok(())
    }
}

/// The outcome of the branch and bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CertifyOutcome {
    /// Ẇ₂ < 0 proven on every box of the shell.
    Certified,
    /// Some boxes at the depth limit could not be proven.
    NotCertified,
    /// The box budget ran out first.
    BudgetExhausted,
}

/// What a leaf of the bisection tree is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LeafKind {
    /// `W₂ > c₂` or `W₂ < c₁` on the whole box.
    Outside,
    /// `Ẇ₂ < 0` on the whole box.
    Proven,
    /// Neither, at the depth limit.
    Failed,
    /// Not evaluated: the budget ran out.
    Open,
}

/// A leaf of the bisection tree with its enclosure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Leaf {
    /// The box.
    pub scaled: ScaledBox,
    /// What it is.
    pub kind: LeafKind,
    /// Its enclosure (`None` for an open leaf).
    pub enclosure: Option<BoxEnclosure>,
}

/// A box that could not be proven, with a sample at its centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedBox {
    /// The box.
    pub scaled: ScaledBox,
    /// Its enclosure.
    pub enclosure: BoxEnclosure,
    /// W₂ at the centre (f64 evaluation, inputs at the fixed point).
    #[serde(with = "super::boxes::extended_f64::scalar")]
    pub center_w2: f64,
    /// Ẇ₂ at the centre: positive means a true violation, negative that the enclosure was
    /// too wide (overestimation).
    #[serde(with = "super::boxes::extended_f64::scalar")]
    pub center_w2_dot: f64,
}

/// The result of a branch and bound.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BnbResultFile")]
pub struct BnbResult {
    /// The outcome.
    pub outcome: CertifyOutcome,
    /// The settings.
    pub settings: BnbSettings,
    /// Boxes evaluated.
    pub boxes: usize,
    /// Deepest bisection reached.
    pub depth: usize,
    /// Leaves of each kind: outside, proven, failed, open.
    pub counts: [usize; 4],
    /// Volume of the proven leaves over the volume of the leaves not outside the shell.
    pub proven_volume_fraction: f64,
    /// Boxes whose evaluation made an undecided point decision.
    pub undecided_boxes: usize,
    /// The failed boxes (at most 20, largest Ẇ₂ at the centre first).
    pub failed: Vec<FailedBox>,
    /// The bisection tree (what a certificate file holds of the leaves; `None` only for a
    /// certificate of the first format, which listed every leaf).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tree: Option<BisectionTree>,
    /// Every leaf: with its enclosure after a branch and bound, rebuilt from the tree
    /// (without enclosures) when read from a file. Not written (the tree is).
    #[serde(skip_serializing)]
    pub leaves: Vec<Leaf>,
}

/// A [`BnbResult`] as a certificate file holds it: the tree (format 2) or every leaf
/// (format 1).
#[derive(Deserialize)]
struct BnbResultFile {
    outcome: CertifyOutcome,
    settings: BnbSettings,
    boxes: usize,
    depth: usize,
    counts: [usize; 4],
    proven_volume_fraction: f64,
    undecided_boxes: usize,
    failed: Vec<FailedBox>,
    #[serde(default)]
    tree: Option<BisectionTree>,
    #[serde(default)]
    leaves: Option<Vec<Leaf>>,
}

impl TryFrom<BnbResultFile> for BnbResult {
    type Error = String;
    fn try_from(f: BnbResultFile) -> Result<BnbResult, String> {
        let leaves = match (&f.tree, f.leaves) {
            (Some(t), _) => t.leaves().map_err(|e| format!("bisection tree: {e}"))?,
            (None, Some(leaves)) => leaves,
            (None, None) => return Err("neither a bisection tree nor leaves".into()),
        };
        Ok(BnbResult {
            outcome: f.outcome,
            settings: f.settings,
            boxes: f.boxes,
            depth: f.depth,
            counts: f.counts,
            proven_volume_fraction: f.proven_volume_fraction,
            undecided_boxes: f.undecided_boxes,
            failed: f.failed,
            tree: f.tree,
            leaves,
        })
    }
}

/// The branch and bound of Ẇ₂ < 0 over the shell `c₁ ≤ W₂ ≤ c₂` within `root`: boxes
/// are evaluated a generation at a time in parallel; a box entirely outside the shell is a
/// leaf, one with `Ẇ₂ < 0` on all of it is a proven leaf, others are bisected along the
/// direction [`split_direction`] chooses, up to `max_depth`. `sample` gives
/// `(W₂, Ẇ₂)` at a point, for the failed boxes' centres.
pub fn branch_and_bound(
    root: ScaledBox,
    half: &[f64; 5],
    s: &BnbSettings,
    enclose: &(dyn Fn(&ScaledBox) -> BoxEnclosure + Sync),
    sample: &(dyn Fn(&[f64; 5]) -> (f64, f64) + Sync),
) -> BnbResult {
    let mut pending = vec![(root, 0usize)];
    // The tree as it grows: `nodes[k]` for the k-th box made, `pending_nodes` aligned with
    // `pending`.
    let mut nodes = vec![TreeNode::Open];
    let mut pending_nodes = vec![0usize];
    let mut boxes = 0;
    let mut depth = 0;
    let mut leaves = Vec::new();
    let mut undecided_boxes = 0;
    let mut exhausted = false;
    let start = std::time::Instant::now();
    let out_of_time = || {
        s.max_seconds
            .is_some_and(|t| start.elapsed().as_secs_f64() > t)
    };
    while !pending.is_empty() {
        if boxes + pending.len() > s.max_boxes || out_of_time() {
            exhausted = true;
            break;
        }
        boxes += pending.len();
        let evaluated = evaluate_generation(&pending, enclose);
        if crate::interrupt::requested() {
            // The caller returns `Interrupted` (the generation was cut short).
            exhausted = true;
            break;
        }
        let mut next = Vec::new();
        let mut next_nodes = Vec::new();
        for ((b, d, e), &node) in evaluated.into_iter().zip(&pending_nodes) {
            depth = depth.max(d);
            undecided_boxes += usize::from(e.undecided > 0);
            let kind = classify(&e, s);
            match kind {
                Some(kind) => {
                    nodes[node] = TreeNode::Leaf(kind);
                    leaves.push(Leaf {
                        scaled: b,
                        kind,
                        enclosure: Some(e),
                    })
                }
                None if d < s.max_depth => {
                    let dir = split_direction(&b, &e, s);
                    let first = nodes.len();
                    nodes[node] = TreeNode::Split(dir as u8, first);
                    nodes.extend([TreeNode::Open, TreeNode::Open]);
                    next.extend(b.split(dir).map(|c| (c, d + 1)));
                    next_nodes.extend([first, first + 1]);
                }
                None => {
                    nodes[node] = TreeNode::Leaf(LeafKind::Failed);
                    leaves.push(Leaf {
                        scaled: b,
                        kind: LeafKind::Failed,
                        enclosure: Some(e),
                    })
                }
            }
        }
        pending = next;
        pending_nodes = next_nodes;
    }
    leaves.extend(pending.iter().map(|(b, _)| Leaf {
        scaled: *b,
        kind: LeafKind::Open,
        enclosure: None,
    }));
    let mut counts = [0; 4];
    let (mut v_proven, mut v_open) = (0.0, 0.0);
    for l in &leaves {
        let v = l.scaled.volume(half);
        match l.kind {
            LeafKind::Outside => counts[0] += 1,
            LeafKind::Proven => {
                counts[1] += 1;
                v_proven += v;
            }
            LeafKind::Failed => {
                counts[2] += 1;
                v_open += v;
            }
            LeafKind::Open => {
                counts[3] += 1;
                v_open += v;
            }
        }
    }
    let mut failed: Vec<FailedBox> = leaves
        .iter()
        .filter(|l| l.kind == LeafKind::Failed)
        .map(|l| {
            let (w2, w2_dot) = sample(&l.scaled.center());
            FailedBox {
                scaled: l.scaled,
                enclosure: l.enclosure.unwrap_or(BoxEnclosure::unknown(1)),
                center_w2: w2,
                center_w2_dot: w2_dot,
            }
        })
        .collect();
    failed.sort_by(|a, b| b.center_w2_dot.total_cmp(&a.center_w2_dot));
    failed.truncate(20);
    let outcome = if exhausted {
        CertifyOutcome::BudgetExhausted
    } else if counts[2] > 0 {
        CertifyOutcome::NotCertified
    } else {
        CertifyOutcome::Certified
    };
    BnbResult {
        outcome,
        settings: *s,
        boxes,
        depth,
        counts,
        proven_volume_fraction: if v_proven + v_open > 0.0 {
            v_proven / (v_proven + v_open)
        } else {
            1.0
        },
        undecided_boxes,
        failed,
        tree: Some(BisectionTree::encode(root, &nodes)),
        leaves,
    }
}

/// A node of the tree while the branch and bound grows it.
#[derive(Debug, Clone, Copy)]
enum TreeNode {
    /// Not evaluated (left when the budget runs out).
    Open,
    /// Bisected along a direction; its halves are nodes `first` and `first + 1`.
    Split(u8, usize),
    /// A leaf.
    Leaf(LeafKind),
}

/// The bisection tree of a branch and bound, the compact form of its leaves in a
/// certificate file: the root box, and every node in preorder as one character — `0`…`4`
/// a node bisected at its midpoint along that direction (the subtree of its lower half
/// follows, then that of its upper half), `o`, `p`, `f`, `n` a leaf outside the shell,
/// proven, failed, open. Rebuilding halves the boxes the same way the branch and bound did
/// ([`ScaledBox::split`]), so every leaf's box comes back bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BisectionTree {
    /// The root box.
    pub root: ScaledBox,
    /// The nodes in preorder.
    pub nodes: String,
}

impl BisectionTree {
    fn code(kind: LeafKind) -> char {
        match kind {
            LeafKind::Outside => 'o',
            LeafKind::Proven => 'p',
            LeafKind::Failed => 'f',
            LeafKind::Open => 'n',
        }
    }

    fn encode(root: ScaledBox, nodes: &[TreeNode]) -> BisectionTree {
        let mut out = String::with_capacity(nodes.len());
        let mut stack = vec![0usize];
        while let Some(k) = stack.pop() {
            match nodes[k] {
                TreeNode::Open => out.push('n'),
                TreeNode::Leaf(kind) => out.push(Self::code(kind)),
                TreeNode::Split(dir, first) => {
                    out.push(char::from(b'0' + dir));
                    // Preorder: the lower half's subtree first.
                    stack.push(first + 1);
                    stack.push(first);
                }
            }
        }
        BisectionTree { root, nodes: out }
    }

    /// The leaves in preorder, their boxes rebuilt from the root; a malformed tree (an
    /// unknown character, a split along a pinned or unknown direction, a tree that ends
    /// early or goes on after its last leaf) is refused with where it goes wrong.
    pub fn leaves(&self) -> Result<Vec<Leaf>, String> {
        let mut leaves = Vec::new();
        let mut stack = vec![self.root];
        let mut chars = self.nodes.char_indices();
        while let Some(b) = stack.pop() {
            let Some((at, c)) = chars.next() else {
                return Err(format!(
                    "the tree ends after {} nodes with {} boxes left to describe",
                    self.nodes.chars().count(),
                    stack.len() + 1
                ));
            };
            let kind = match c {
                'o' => LeafKind::Outside,
                'p' => LeafKind::Proven,
                'f' => LeafKind::Failed,
                'n' => LeafKind::Open,
                '0'..='4' => {
                    let dir = c as usize - '0' as usize;
                    if b.hi[dir].partial_cmp(&b.lo[dir]) != Some(std::cmp::Ordering::Greater) {
                        return Err(format!(
                            "node {at} bisects direction {dir}, which has no width there"
                        ));
                    }
                    let [lower, upper] = b.split(dir);
                    stack.push(upper);
                    stack.push(lower);
                    continue;
                }
                other => {
                    return Err(format!(
                        "node {at} is {other:?}, not one of 0-4, o, p, f, n"
                    ))
                }
            };
            leaves.push(Leaf {
                scaled: b,
                kind,
                enclosure: None,
            });
        }
        if let Some((at, _)) = chars.next() {
            return Err(format!(
                "the tree goes on after its last leaf, at node {at}"
            ));
        }
        Ok(leaves)
    }
}

/// One generation of boxes (with their depths) enclosed in parallel, in order.
pub(super) fn evaluate_generation(
    pending: &[(ScaledBox, usize)],
    enclose: &(dyn Fn(&ScaledBox) -> BoxEnclosure + Sync),
) -> Vec<(ScaledBox, usize, BoxEnclosure)> {
    // In chunks, so that a stop asked for ([`crate::interrupt`]) is seen within one chunk.
    let mut out = Vec::with_capacity(pending.len());
    for chunk in pending.chunks(1024) {
        if crate::interrupt::requested() {
            break;
        }
        out.par_extend(chunk.par_iter().map(|(b, d)| (*b, *d, enclose(b))));
    }
    out
}

/// The direction to bisect an unclassified box along: the *smear* rule (the scaled offset
/// that adds most width to the enclosure that failed). If the box's midpoint lies outside
/// the shell, the box is probably outside it and W₂'s enclosure is what is too wide;
/// otherwise Ẇ₂'s. Directions of zero width are never chosen; without usable widths (an
/// undecided box) the widest direction.
pub fn split_direction(b: &ScaledBox, e: &BoxEnclosure, s: &BnbSettings) -> usize {
    let in_shell = e.w2_mid >= s.c1 && e.w2_mid <= s.c2;
    let widths = if in_shell {
        &e.w2_dot_width_by_variable
    } else {
        &e.w2_width_by_variable
    };
    (0..5)
        .filter(|&i| b.hi[i] > b.lo[i] && widths[i].is_finite())
        .max_by(|&i, &j| widths[i].total_cmp(&widths[j]))
        .filter(|&i| widths[i] > 0.0)
        .unwrap_or_else(|| b.widest())
}

/// Outside, proven, or neither (`None`) — never decided from an invalid enclosure.
pub(super) fn classify(e: &BoxEnclosure, s: &BnbSettings) -> Option<LeafKind> {
    if e.undecided > 0 {
        None
    } else if e.w2[0] > s.c2 || e.w2[1] < s.c1 {
        Some(LeafKind::Outside)
    } else if e.w2_dot[1] < 0.0 && !e.w2_may_jump {
        Some(LeafKind::Proven)
    } else {
        None
    }
}
