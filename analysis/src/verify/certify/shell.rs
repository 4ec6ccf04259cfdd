//! A certificate for any law with the capability: interval branch and bound of Ẇ < 0 over a
//! shell {c₁ ≤ W ≤ c₂} of the law's own Lyapunov function, along the law's closed loop on
//! its own model ([`CertifiableLaw`], [`certify_law_shell`], [`recheck_law_shell`]).
//!
//! The paper's certificate ([`super::CertifyProblem`]) knows the paper's structure (the
//! inputs at the law's fixed point, the switch surfaces of θ_c, W₂'s known offsets). This
//! one asks a law for one thing only: `W` and `Ẇ` as one function of N offsets from the
//! law's equilibrium, written once over any [`LawScalar`], so that the same code runs on
//! `f64` and on [`IntervalHessian`] (value, gradient and Hessian enclosed over a box).
//!
//! **The box** is `s ∈ [−1, 1]ᴺ`, the offsets `e_i = w_i s_i` with the half-widths `w_i` of
//! [`CertifiableLaw::coordinates`]. **One box** `S` (midpoint `m`, radii `r`, `d = s − m`)
//! is enclosed, for `g = W` and `g = Ẇ`, by the intersection of
//! - the natural extension `g(S)` (the value part of one [`IntervalHessian`] evaluation),
//! - the mean-value form `g(m) + Σ_j ∂_j g(S) d_j`,
//! - the second-order form `g(m) + Σ_j ∂_j g(m) d_j + ½ Σ_j ∂²_jj g(S) d_j² + Σ_{j<k} ∂²_jk g(S) d_j d_k`
//!   (with `d_j² ∈ [0, r_j²]`), nearly exact for the nearly quadratic W and Ẇ of a loop
//!   near its equilibrium,
//!
//! the two forms only where the evaluation decided every branch and joined none (the law is
//! smooth on the box: no saturation, clip or limit switches inside it). Every point decision
//! an interval cannot take soundly is counted ([`track`]); a box with one is never proven nor
//! discarded.
//!
//! **Classification**: outside (`W > c₂` or `W < c₁` on all of S), proven (`Ẇ < 0` on all
//! of S, the law smooth on it), or bisected along the coordinate that adds most width to
//! Ẇ's second-order form (to W's where W decides nothing yet), each generation of boxes in
//! parallel, up to the depth and box budgets. **Faces**: `W > c₂` is proven on each of the
//! 2N faces of the box by its own bisection, so that the sublevel set {W ≤ c₂} lies inside
//! the box: a certified shell then proves that every trajectory of the model's closed loop
//! that starts in {W ≤ c₂} enters {W ≤ c₁} and stays in {W ≤ c₂}.
//!
//! **The file** lists every leaf by its bisection path; [`recheck_law_shell`] checks that the
//! paths are the leaves of one bisection tree of the box (prefix-free, each node split along
//! one coordinate, Σ 2^−depth = 1: they tile the box) and re-evaluates every leaf's claim and
//! the faces on a law rebuilt from the file.

use super::boxes::extended_f64;
use super::{CertifyOutcome, LeafKind};
use crate::error::AnalysisError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use std::time::Instant;
use waverider_design::LawScalar;
use waverider_interval::{track, Interval, IntervalHessian, Tally};

/// One coordinate of a law's certificate: an offset from the law's equilibrium.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShellCoordinate {
    /// Its name with the unit (`"h_err_m"`).
    pub name: String,
    /// The half-width of the box along it, in that unit (> 0).
    pub half_width: f64,
}

/// The largest level of W whose sublevel set the law's smooth region holds, and what bounds
/// it ([`CertifiableLaw::largest_level`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelLimit {
    /// The level.
    pub level: f64,
    /// What reaches it first (`"the elevator's upper limit"`…).
    pub limited_by: String,
}

/// The capability a law needs for [`certify_law_shell`]: its Lyapunov function and the
/// function's rate along the law's closed loop on the law's own model, written once over any
/// [`LawScalar`] (`f64`, dual numbers, intervals, interval Hessians).
///
/// `N` is the number of offsets (the vehicle's states and the law's own).
pub trait CertifiableLaw<const N: usize>: Sync {
    /// The law's name (`"lqr"`).
    fn law_name(&self) -> &'static str;

    /// The certificate's coordinates: names, units and half-widths of the box.
    fn coordinates(&self) -> [ShellCoordinate; N];

    /// `[W, Ẇ]` at the offsets `e` (in the units of [`CertifiableLaw::coordinates`]) along
    /// the closed loop of the law on its own model. Branches (saturations, clips, limits)
    /// go through `waverider_interval::piecewise`, so that an interval box on which one
    /// switches is known to be non-smooth.
    fn lyapunov_and_rate<D: LawScalar>(&self, e: &[D; N]) -> [D; 2];

    /// `W` alone at the offsets `e`. The default takes it from
    /// [`CertifiableLaw::lyapunov_and_rate`]; a law whose W has no branch of its own should
    /// say so here, so that W's enclosure keeps its Taylor forms on a box where the closed
    /// loop (and so Ẇ) switches.
    fn lyapunov<D: LawScalar>(&self, e: &[D; N]) -> D {
        self.lyapunov_and_rate(e)[0]
    }

    /// The largest level of W whose sublevel set lies in the law's smooth region, if the
    /// law knows it (the default shell's c₂ is a fraction of it).
    fn largest_level(&self) -> Option<LevelLimit> {
        None
    }
}

/// A quadratic Lyapunov function `W = eᵀPe` whose rate along a linear(ised) loop is
/// `−eᵀMe` (P from a Riccati or a Lyapunov equation), with the **modal coordinates** a
/// certificate needs: with `P = LLᵀ` and `L⁻¹ML⁻ᵀ = UΛUᵀ`, `e = V s`, `V = L⁻ᵀU`, makes
/// `W = |s|²` and the linear rate `−Σ λ_k s_k²` (decay rates `λ`, ascending).
///
/// In the loop's own states the ellipsoids of W are long and thin: an interval box around a
/// point of a shell overestimates W and Ẇ by their cross terms, and the bisection needs of
/// the order of `cond(P)^{N/2}` boxes. In the modal coordinates only the spread of the rates
/// and the loop's nonlinearity are left to it.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadraticLyapunov<const N: usize> {
    p: nalgebra::SMatrix<f64, N, N>,
    v: nalgebra::SMatrix<f64, N, N>,
    rates: [f64; N],
}

impl<const N: usize> QuadraticLyapunov<N> {
    /// From P (symmetric positive definite) and M (symmetric positive definite: the rate
    /// of the linear loop is `−eᵀMe`). Refused, naming which, when either is not.
    pub fn new(
        p: &nalgebra::SMatrix<f64, N, N>,
        m: &nalgebra::SMatrix<f64, N, N>,
    ) -> Result<QuadraticLyapunov<N>, AnalysisError> {
        let refuse = |what: &str| {
            AnalysisError::invalid_input("Lyapunov function", f64::NAN, what.to_string())
        };
        let l = p
            .cholesky()
            .ok_or_else(|| refuse("P is not symmetric positive definite"))?
            .l();
        let l_inv = l
            .try_inverse()
            .ok_or_else(|| refuse("the Cholesky factor of P is singular"))?;
        let c = l_inv * m * l_inv.transpose();
        let c = nalgebra::DMatrix::from_column_slice(N, N, (0.5 * (c + c.transpose())).as_slice());
        let eigen = nalgebra::SymmetricEigen::new(c);
        let mut order: Vec<usize> = (0..N).collect();
        order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
        let u = nalgebra::SMatrix::<f64, N, N>::from_fn(|r, k| eigen.eigenvectors[(r, order[k])]);
        let rates: [f64; N] = std::array::from_fn(|k| eigen.eigenvalues[order[k]]);
        if rates.first().is_some_and(|r| r.is_nan() || *r <= 0.0) {
            return Err(refuse(
                "M is not positive definite: W does not decrease strictly",
            ));
        }
        Ok(QuadraticLyapunov {
            p: *p,
            v: l_inv.transpose() * u,
            rates,
        })
    }

    /// P.
    pub fn p(&self) -> &nalgebra::SMatrix<f64, N, N> {
        &self.p
    }

    /// V: `e = V s`.
    pub fn v(&self) -> &nalgebra::SMatrix<f64, N, N> {
        &self.v
    }

    /// The decay rates `λ` along the modal coordinates, ascending.
    pub fn rates(&self) -> [f64; N] {
        self.rates
    }

    /// `e = V s`, on any scalar.
    pub fn state<D: LawScalar>(&self, s: &[D; N]) -> [D; N] {
        std::array::from_fn(|i| (0..N).fold(D::zero(), |acc, k| acc + s[k] * self.v[(i, k)]))
    }

    /// `W = eᵀPe`, on any scalar.
    pub fn value<D: LawScalar>(&self, e: &[D; N]) -> D {
        (0..N).fold(D::zero(), |acc, i| {
            acc + e[i] * (0..N).fold(D::zero(), |a, j| a + e[j] * self.p[(i, j)])
        })
    }

    /// `Ẇ = 2 ėᵀPe`, on any scalar.
    pub fn rate<D: LawScalar>(&self, e: &[D; N], e_dot: &[D; N]) -> D {
        (0..N).fold(D::zero(), |acc, i| {
            acc + e_dot[i] * (0..N).fold(D::zero(), |a, j| a + e[j] * self.p[(i, j)])
        }) * 2.0
    }

    /// The level of the ellipsoid `{W ≤ c}` that touches the plane `a·e = m`:
    /// `c = m² / (aᵀP⁻¹a)`, `P⁻¹ = VVᵀ` (0 for a margin that is not positive).
    pub fn level_within(&self, a: &nalgebra::SVector<f64, N>, margin: f64) -> f64 {
        if margin > 0.0 {
            margin * margin / (self.v.transpose() * a).norm_squared()
        } else {
            0.0
        }
    }

    /// The largest level whose sublevel set lies in every half-space `a·e ≤ m` of
    /// `half_spaces` (each named), and the one that bounds it (the first of equal ones);
    /// `None` for no half-space. A linear law's [`CertifiableLaw::largest_level`]: the
    /// half-spaces where nothing saturates, clips or leaves a limit.
    pub fn level_limit<'a>(
        &self,
        half_spaces: impl IntoIterator<Item = (nalgebra::SVector<f64, N>, f64, &'a str)>,
    ) -> Option<LevelLimit> {
        half_spaces
            .into_iter()
            .map(|(a, m, name)| LevelLimit {
                level: self.level_within(&a, m),
                limited_by: name.to_string(),
            })
            .min_by(|x, y| x.level.total_cmp(&y.level))
    }

    /// The largest offset of each state within `{W ≤ c}`: `√(c (P⁻¹)_ii)`.
    pub fn extent(&self, c: f64) -> [f64; N] {
        std::array::from_fn(|i| (c * self.v.row(i).norm_squared()).sqrt())
    }
}

/// The shell and the budgets of [`certify_law_shell`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShellSettings {
    /// Inner level: `W < c₁` is excluded (Ẇ → 0 at the equilibrium).
    pub c1: f64,
    /// Outer level.
    pub c2: f64,
    /// Boxes evaluated at most (the faces' boxes included).
    pub max_boxes: usize,
    /// Bisections of one box at most (≤ 100).
    pub max_depth: usize,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
}

impl ShellSettings {
    /// Checks the levels and the budgets, naming the first bad one.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |name: &str, value: f64, reason: &str| {
            Err(AnalysisError::invalid_input(name, value, reason))
        };
        if !(self.c1.is_finite() && self.c1 > 0.0) {
            return bad("c1", self.c1, "must be finite and positive");
        }
        if !(self.c2.is_finite() && self.c2 > self.c1) {
            return bad("c2", self.c2, "must be finite and above c1");
        }
        if self.max_boxes == 0 {
            return bad("max boxes", 0.0, "must be at least 1");
        }
        if self.max_depth > MAX_DEPTH {
            return bad(
                "max depth",
                self.max_depth as f64,
                "must be at most 100 (the tiling check counts in 2^-depth units)",
            );
        }
        if self.threads == Some(0) {
            return bad("threads", 0.0, "must be at least 1");
        }
        Ok(())
    }
}

const MAX_DEPTH: usize = 100;

/// Why a leaf could not be proven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShellObstruction {
    /// Ẇ > 0 at the box's centre, inside the shell: the function does not decrease there
    /// (a counterexample; such a box is not bisected further).
    Violation,
    /// The law switches inside the box (a saturation, a clip, a limit): the forms do not
    /// hold across it, and the flow itself may change there.
    LawSwitches,
    /// A point decision of the model or the law could not be taken on the box.
    Undecided,
    /// Ẇ < 0 at the centre, but the enclosure is still too wide at the depth limit.
    Overestimation,
}

impl ShellObstruction {
    /// A short reading for tables.
    pub fn reading(self) -> &'static str {
        match self {
            ShellObstruction::Violation => "violation (Wdot > 0 at the centre)",
            ShellObstruction::LawSwitches => "the law switches in the box",
            ShellObstruction::Undecided => "undecided branch",
            ShellObstruction::Overestimation => "overestimation",
        }
    }
}

/// A leaf of the bisection tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShellLeaf {
    /// The bisection path from the whole box: per split, the coordinate as a letter, lower
    /// case for the lower half and upper case for the upper half (`"aB"`: the lower half
    /// along coordinate 0, then the upper half of that along coordinate 1).
    pub path: String,
    /// What the leaf is.
    pub kind: LeafKind,
    /// W enclosed over the leaf (lower, upper).
    #[serde(with = "extended_f64::arr")]
    pub w: [f64; 2],
    /// Ẇ enclosed over the leaf (lower, upper).
    #[serde(with = "extended_f64::arr")]
    pub w_dot: [f64; 2],
}

/// A leaf that could not be proven, read at its centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShellFailure {
    /// The leaf's path.
    pub path: String,
    /// The offsets at the centre, in the coordinates' units.
    pub center: Vec<f64>,
    /// W at the centre (f64 evaluation).
    pub center_w: f64,
    /// Ẇ at the centre (f64 evaluation).
    pub center_w_dot: f64,
    /// Ẇ's upper bound over the leaf.
    #[serde(with = "extended_f64::scalar")]
    pub w_dot_hi: f64,
    /// Why it failed.
    pub obstruction: ShellObstruction,
}

/// A law's certificate: its summary and every leaf (in the file, the summary's fields
/// and `leaves` side by side).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShellCertificate {
    /// The shell, the outcome and the counts.
    #[serde(flatten)]
    pub summary: ShellSummary,
    /// Every leaf.
    pub leaves: Vec<ShellLeaf>,
}

/// What a law's certificate found, without its leaves (what a command prints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShellSummary {
    /// The law.
    pub law: String,
    /// The coordinates of the box.
    pub coordinates: Vec<ShellCoordinate>,
    /// The settings of the run.
    pub settings: ShellSettings,
    /// What bounds the law's smooth region, if the law said.
    pub level_limit: Option<LevelLimit>,
    /// The outcome: certified only if every leaf is outside or proven and every face is.
    pub outcome: CertifyOutcome,
    /// `W > c₂` proven on every face of the box.
    pub faces_proven: bool,
    /// Boxes evaluated (shell and faces).
    pub boxes: usize,
    /// The deepest bisection.
    pub depth: usize,
    /// Leaves outside the shell.
    pub leaves_outside: usize,
    /// Leaves with Ẇ < 0 proven.
    pub leaves_proven: usize,
    /// Leaves not proven: at the depth limit, or with a counterexample at their centre.
    pub leaves_failed: usize,
    /// Leaves never evaluated (the budget ran out).
    pub leaves_open: usize,
    /// Boxes on which an evaluation took an undecided branch.
    pub undecided_boxes: usize,
    /// Wall time, s.
    pub seconds: f64,
    /// The failed leaves, largest Ẇ at the centre first (at most 20).
    pub failed: Vec<ShellFailure>,
}

impl ShellSummary {
    /// `c₂ / c₁`.
    pub fn level_ratio(&self) -> f64 {
        self.settings.c2 / self.settings.c1
    }

    /// The message of a run that certified nothing, or `None` for a certificate.
    pub fn failure(&self) -> Option<String> {
        match self.outcome {
            CertifyOutcome::Certified => None,
            CertifyOutcome::BudgetExhausted => Some(format!(
                "the box budget ran out after {} boxes ({} leaves open)",
                self.boxes, self.leaves_open
            )),
            CertifyOutcome::NotCertified => Some(match self.failed.first() {
                Some(f) => format!(
                    "{} leaves not proven at depth {}; the worst: {} (W = {:.4e}, Wdot = {:.4e} at its centre)",
                    self.leaves_failed,
                    self.settings.max_depth,
                    f.obstruction.reading(),
                    f.center_w,
                    f.center_w_dot
                ),
                None if !self.faces_proven => {
                    "W > c2 could not be proven on every face of the box".to_string()
                }
                None => "not certified".to_string(),
            }),
        }
    }
}

/// The enclosures of one box.
#[derive(Debug, Clone, Copy)]
struct Enclosure {
    w: Interval,
    w_dot: Interval,
    /// Every branch of W's evaluation decided (W's enclosure is sound).
    decided: bool,
    /// Every branch of Ẇ's evaluation decided.
    rate_decided: bool,
    /// Every branch of Ẇ's evaluation decided, and none joined (the closed loop is smooth
    /// on the box: Ẇ's enclosure is sound and its forms hold).
    smooth: bool,
    /// The coordinate whose bisection narrows the failing enclosure most.
    split_w: usize,
    split_w_dot: usize,
}

/// A box of scaled offsets as lower and upper ends.
#[derive(Debug, Clone)]
struct Node<const N: usize> {
    path: Vec<u8>,
    lo: [f64; N],
    hi: [f64; N],
}

impl<const N: usize> Node<N> {
    fn root() -> Node<N> {
        Node {
            path: Vec::new(),
            lo: [-1.0; N],
            hi: [1.0; N],
        }
    }

    /// The two halves along `j` (exact: the midpoint of dyadic ends is dyadic).
    fn split(&self, j: usize) -> [Node<N>; 2] {
        let mid = 0.5 * (self.lo[j] + self.hi[j]);
        let mut lower = self.clone();
        let mut upper = self.clone();
        lower.hi[j] = mid;
        upper.lo[j] = mid;
        lower.path.push(step(j, false));
        upper.path.push(step(j, true));
        [lower, upper]
    }

    fn path_string(&self) -> String {
        self.path.iter().map(|&b| b as char).collect()
    }
}

fn step(j: usize, upper: bool) -> u8 {
    (if upper { b'A' } else { b'a' }) + j as u8
}

/// The node a path names, or why the path is not one of an N-box.
fn node_of<const N: usize>(path: &str) -> Result<Node<N>, String> {
    let mut node = Node::root();
    for c in path.bytes() {
        let (j, upper) = match c {
            b'a'..=b'z' => ((c - b'a') as usize, false),
            b'A'..=b'Z' => ((c - b'A') as usize, true),
            _ => return Err(format!("path {path:?}: {:?} is not a step", c as char)),
        };
        if j >= N {
            return Err(format!("path {path:?}: coordinate {j} of {N}"));
        }
        let [l, u] = node.split(j);
        node = if upper { u } else { l };
    }
    node.path = path.bytes().collect();
    Ok(node)
}

/// `g(m) + Σ_j (∂_j g(m) d_j + ½ ∂²_jj g(S) d_j²) + Σ_{j<k} ∂²_jk g(S) d_j d_k`, each
/// coordinate's own quadratic ranged as one function of `d_j` ([`quadratic_range`]): exact
/// for a separable quadratic, where the sum of the two terms' separate ranges is not.
fn second_order<const N: usize, const T: usize>(
    at_mid: &IntervalHessian<N, T>,
    over: &IntervalHessian<N, T>,
    d: &[Interval; N],
    r: &[f64; N],
) -> Interval {
    let g = at_mid.gradient();
    let mut acc = at_mid.value();
    for j in 0..N {
        acc += quadratic_range(g[j], over.hessian(j, j) * 0.5, r[j]);
        for k in j + 1..N {
            acc += over.hessian(j, k) * (d[j] * d[k]);
        }
    }
    acc
}

/// An enclosure of `{a t + b t² : a ∈ A, b ∈ B, |t| ≤ r}`. For fixed `t` the expression is
/// linear in `(a, b)`, so its extremes over `A × B` are at the four corners; for each corner
/// the range over `t` is the hull of the ends `t = ±r` and, where the vertex
/// `t* = −a/(2b)` lies inside, the vertex value `−a²/(4b)`, each evaluated in interval
/// arithmetic.
fn quadratic_range(a: Interval, b: Interval, r: f64) -> Interval {
    if !(a.is_bounded() && b.is_bounded()) {
        return a * Interval::try_new(-r, r).unwrap_or(Interval::ENTIRE)
            + b * Interval::try_new(0.0, r * r).unwrap_or(Interval::ENTIRE);
    }
    let rr = Interval::point(r);
    let mut out: Option<Interval> = None;
    let mut join = |x: Interval| {
        out = Some(match out {
            None => x,
            Some(o) => o.hull(&x),
        })
    };
    for av in [a.lo(), a.hi()] {
        for bv in [b.lo(), b.hi()] {
            let (ai, bi) = (Interval::point(av), Interval::point(bv));
            join(ai * rr + bi * rr.sqr());
            join(-(ai * rr) + bi * rr.sqr());
            if bv != 0.0 && (av / (2.0 * bv)).abs() < r {
                join(-(ai.sqr()) / (bi * 4.0));
            }
        }
    }
    out.unwrap_or(Interval::ENTIRE)
}

/// The width each coordinate adds to the second-order form.
fn widest<const N: usize, const T: usize>(
    at_mid: &IntervalHessian<N, T>,
    over: &IntervalHessian<N, T>,
    r: &[f64; N],
) -> usize {
    let g = at_mid.gradient();
    let mut best = (0, -1.0);
    for j in 0..N {
        let mut c = g[j].mag() * r[j];
        for k in 0..N {
            c += over.hessian(j, k).mag() * r[j] * r[k];
        }
        if c > best.1 {
            best = (j, c);
        }
    }
    best.0
}

fn evaluate<L: CertifiableLaw<N>, const N: usize, const T: usize>(
    law: &L,
    half: &[f64; N],
    vars: [Interval; N],
) -> (
    (IntervalHessian<N, T>, Tally),
    (IntervalHessian<N, T>, Tally),
) {
    let e = || -> [IntervalHessian<N, T>; N] {
        std::array::from_fn(|j| IntervalHessian::variable(vars[j], j) * half[j])
    };
    let w = track(|| law.lyapunov(&e()));
    let ([_, w_dot], t) = track(|| law.lyapunov_and_rate(&e()));
    (w, (w_dot, t))
}

/// One function's enclosure over a box from its evaluations over the box and at the
/// midpoint (module docs), whether the box decides it soundly and whether its forms hold.
fn enclosure_of<const N: usize, const T: usize>(
    over: &(IntervalHessian<N, T>, Tally),
    at_mid: &(IntervalHessian<N, T>, Tally),
    d: &[Interval; N],
    r: &[f64; N],
) -> (Interval, bool, bool, usize) {
    let decided = over.1.total() == 0;
    let smooth =
        decided && over.1.straddles == 0 && at_mid.1.total() == 0 && at_mid.1.straddles == 0;
    let natural = over.0.value();
    if !smooth {
        let j = (0..N).max_by(|&a, &b| r[a].total_cmp(&r[b])).unwrap_or(0);
        return (natural, decided, false, j);
    }
    let grad = over.0.gradient();
    let mut first = at_mid.0.value();
    for j in 0..N {
        first += grad[j] * d[j];
    }
    let second = second_order(&at_mid.0, &over.0, d, r);
    // Each is an enclosure of the same values: their meet is one too (an empty meet would
    // be a rounding artefact of nearly equal bounds; the natural one then stands).
    let meet = natural
        .intersect(&first)
        .and_then(|x| x.intersect(&second))
        .unwrap_or(natural);
    (meet, decided, true, widest(&at_mid.0, &over.0, r))
}

fn enclose<L: CertifiableLaw<N>, const N: usize, const T: usize>(
    law: &L,
    half: &[f64; N],
    node: &Node<N>,
) -> Enclosure {
    let boxed: [Interval; N] = std::array::from_fn(|j| {
        Interval::try_new(node.lo[j], node.hi[j]).unwrap_or(Interval::ENTIRE)
    });
    let mid: [f64; N] = std::array::from_fn(|j| 0.5 * (node.lo[j] + node.hi[j]));
    let r: [f64; N] = std::array::from_fn(|j| 0.5 * (node.hi[j] - node.lo[j]));
    // d = s − m over the box, enclosed outward (the ends are dyadic, the differences exact).
    let d: [Interval; N] = std::array::from_fn(|j| boxed[j] - Interval::point(mid[j]));
    let (w, w_dot) = evaluate::<L, N, T>(law, half, boxed);
    let (w_m, w_dot_m) = evaluate::<L, N, T>(law, half, mid.map(Interval::point));
    let (w, w_decided, _, split_w) = enclosure_of(&w, &w_m, &d, &r);
    let (w_dot, rate_decided, smooth, split_w_dot) = enclosure_of(&w_dot, &w_dot_m, &d, &r);
    Enclosure {
        w,
        w_dot,
        decided: w_decided,
        rate_decided,
        smooth: rate_decided && smooth,
        split_w,
        split_w_dot,
    }
}

/// What a box is against the shell.
fn classify(enc: &Enclosure, c1: f64, c2: f64) -> Option<LeafKind> {
    if enc.decided && (enc.w.lo() > c2 || enc.w.hi() < c1) {
        Some(LeafKind::Outside)
    } else if enc.smooth && enc.w_dot.hi() < 0.0 {
        Some(LeafKind::Proven)
    } else {
        None
    }
}

fn check_triangle<const N: usize, const T: usize>() -> Result<(), AnalysisError> {
    if T != N * (N + 1) / 2 || N == 0 || N > 26 {
        return Err(AnalysisError::invalid_input(
            "certificate dimension",
            N as f64,
            format!("needs 1 to 26 coordinates and T = N(N+1)/2 (T = {T})"),
        ));
    }
    Ok(())
}

fn half_widths<const N: usize>(
    coordinates: &[ShellCoordinate; N],
) -> Result<[f64; N], AnalysisError> {
    for c in coordinates {
        if !(c.half_width.is_finite() && c.half_width > 0.0) {
            return Err(AnalysisError::invalid_input(
                format!("half-width of {}", c.name),
                c.half_width,
                "must be finite and positive",
            ));
        }
    }
    Ok(std::array::from_fn(|j| coordinates[j].half_width))
}

fn threads_or_all<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> T + Send,
) -> Result<T, AnalysisError> {
    crate::parallel::on_threads(threads, work)
}

/// Proves `W > c₂` on every face of the box by bisection of the face (the boxes it took, and
/// whether it holds).
fn faces_hold<L: CertifiableLaw<N>, const N: usize, const T: usize>(
    law: &L,
    half: &[f64; N],
    c2: f64,
    max_depth: usize,
    max_boxes: usize,
) -> (bool, usize) {
    let mut boxes = 0;
    let mut queue: Vec<(Node<N>, usize)> = Vec::new();
    for j in 0..N {
        for end in [-1.0, 1.0] {
            let mut face = Node::root();
            face.lo[j] = end;
            face.hi[j] = end;
            queue.push((face, 0));
        }
    }
    while !queue.is_empty() {
        if boxes + queue.len() > max_boxes {
            return (false, boxes);
        }
        boxes += queue.len();
        let results: Vec<Enclosure> = queue
            .par_iter()
            .map(|(n, _)| enclose::<L, N, T>(law, half, n))
            .collect();
        let mut next = Vec::new();
        for ((node, depth), enc) in queue.into_iter().zip(results) {
            if enc.decided && enc.w.lo() > c2 {
                continue;
            }
            if depth >= max_depth {
                return (false, boxes);
            }
            // Split the widest free coordinate of the face.
            let j = (0..N)
                .filter(|&j| node.hi[j] > node.lo[j])
                .max_by(|&a, &b| (node.hi[a] - node.lo[a]).total_cmp(&(node.hi[b] - node.lo[b])))
                .unwrap_or(0);
            for child in node.split(j) {
                next.push((child, depth + 1));
            }
        }
        queue = next;
    }
    (true, boxes)
}

/// Certifies `Ẇ < 0` on the shell `{c₁ ≤ W ≤ c₂}` of `law`'s box (module docs), and `W > c₂`
/// on the box's faces. `T` is `N(N+1)/2` (the Hessian's triangle).
pub fn certify_law_shell<L: CertifiableLaw<N>, const N: usize, const T: usize>(
    law: &L,
    settings: &ShellSettings,
) -> Result<ShellCertificate, AnalysisError> {
    check_triangle::<N, T>()?;
    settings.validate()?;
    let level_limit = law.largest_level();
    if let Some(limit) = &level_limit {
        if settings.c2 >= limit.level {
            return Err(AnalysisError::invalid_input(
                "c2",
                settings.c2,
                format!(
                    "must be below {:.6}, the largest level of W where law {:?} is smooth \
                     (bounded by {}): a box across a switch is never proven",
                    limit.level,
                    law.law_name(),
                    limit.limited_by
                ),
            ));
        }
    }
    let coordinates = law.coordinates();
    let half = half_widths(&coordinates)?;
    let started = Instant::now();
    let (c1, c2) = (settings.c1, settings.c2);
    let violated_at_center = |n: &Node<N>| {
        let c: [f64; N] = std::array::from_fn(|j| half[j] * 0.5 * (n.lo[j] + n.hi[j]));
        let [w, w_dot] = law.lyapunov_and_rate::<f64>(&c);
        w_dot > 0.0 && (c1..=c2).contains(&w)
    };
    let run = || {
        let mut queue = vec![Node::<N>::root()];
        let mut leaves: Vec<(Node<N>, LeafKind, Enclosure)> = Vec::new();
        let mut boxes = 0usize;
        let mut undecided = 0usize;
        let mut open: Vec<Node<N>> = Vec::new();
        while !queue.is_empty() {
            if boxes + queue.len() > settings.max_boxes {
                open = queue;
                break;
            }
            boxes += queue.len();
            let encs: Vec<Enclosure> = queue
                .par_iter()
                .map(|n| enclose::<L, N, T>(law, &half, n))
                .collect();
            let mut next = Vec::with_capacity(2 * queue.len());
            for (node, enc) in queue.into_iter().zip(encs) {
                undecided += usize::from(!(enc.decided && enc.rate_decided));
                if let Some(kind) = classify(&enc, c1, c2) {
                    leaves.push((node, kind, enc));
                } else if node.path.len() >= settings.max_depth || violated_at_center(&node) {
                    // At the depth limit, or a counterexample: Ẇ > 0 at the centre, inside
                    // the shell (no bisection can prove such a box).
                    leaves.push((node, LeafKind::Failed, enc));
                } else {
                    // Where the loop switches on the box (it reaches beyond the smooth region)
                    // or W's enclosure straddles both levels, only W can decide the box:
                    // narrow W's; otherwise Ẇ's.
                    let j = if !enc.smooth || (enc.w.lo() <= c1 && enc.w.hi() >= c2) {
                        enc.split_w
                    } else {
                        enc.split_w_dot
                    };
                    next.extend(node.split(j));
                }
            }
            queue = next;
        }
        let face_budget = settings.max_boxes.saturating_sub(boxes).max(1);
        let (faces, face_boxes) =
            faces_hold::<L, N, T>(law, &half, c2, settings.max_depth, face_budget);
        (leaves, open, boxes + face_boxes, undecided, faces)
    };
    let (leaves, open, boxes, undecided_boxes, faces_proven) =
        threads_or_all(settings.threads, run)?;

    let center_of =
        |n: &Node<N>| -> [f64; N] { std::array::from_fn(|j| half[j] * 0.5 * (n.lo[j] + n.hi[j])) };
    let mut failed: Vec<ShellFailure> = leaves
        .iter()
        .filter(|(_, k, _)| *k == LeafKind::Failed)
        .map(|(n, _, enc)| {
            let c = center_of(n);
            let [w, w_dot] = law.lyapunov_and_rate::<f64>(&c);
            let obstruction = if w_dot > 0.0 && (c1..=c2).contains(&w) {
                ShellObstruction::Violation
            } else if !(enc.decided && enc.rate_decided) {
                ShellObstruction::Undecided
            } else if !enc.smooth {
                ShellObstruction::LawSwitches
            } else {
                ShellObstruction::Overestimation
            };
            ShellFailure {
                path: n.path_string(),
                center: c.to_vec(),
                center_w: w,
                center_w_dot: w_dot,
                w_dot_hi: enc.w_dot.hi(),
                obstruction,
            }
        })
        .collect();
    failed.sort_by(|a, b| b.center_w_dot.total_cmp(&a.center_w_dot));
    let count = |kind: LeafKind| leaves.iter().filter(|(_, k, _)| *k == kind).count();
    let (leaves_outside, leaves_proven, leaves_failed) = (
        count(LeafKind::Outside),
        count(LeafKind::Proven),
        count(LeafKind::Failed),
    );
    failed.truncate(20);
    let leaves_open = open.len();
    let depth = leaves
        .iter()
        .map(|(n, _, _)| n.path.len())
        .chain(open.iter().map(|n| n.path.len()))
        .max()
        .unwrap_or(0);
    let outcome = if leaves_open > 0 {
        CertifyOutcome::BudgetExhausted
    } else if leaves_failed > 0 || !faces_proven {
        CertifyOutcome::NotCertified
    } else {
        CertifyOutcome::Certified
    };
    let mut all: Vec<ShellLeaf> = leaves
        .into_iter()
        .map(|(n, kind, enc)| ShellLeaf {
            path: n.path_string(),
            kind,
            w: [enc.w.lo(), enc.w.hi()],
            w_dot: [enc.w_dot.lo(), enc.w_dot.hi()],
        })
        .chain(open.into_iter().map(|n| ShellLeaf {
            path: n.path_string(),
            kind: LeafKind::Open,
            w: [f64::NEG_INFINITY, f64::INFINITY],
            w_dot: [f64::NEG_INFINITY, f64::INFINITY],
        }))
        .collect();
    all.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(ShellCertificate {
        summary: ShellSummary {
            law: law.law_name().to_string(),
            coordinates: coordinates.to_vec(),
            settings: *settings,
            level_limit,
            outcome,
            faces_proven,
            boxes,
            depth,
            leaves_outside,
            leaves_proven,
            leaves_failed,
            leaves_open,
            undecided_boxes,
            seconds: started.elapsed().as_secs_f64(),
            failed,
        },
        leaves: all,
    })
}

/// The verdict of [`recheck_law_shell`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShellVerdict {
    /// Leaves re-checked.
    pub leaves: usize,
    /// The certificate holds: its leaves tile the box, every leaf's claim holds again, the
    /// faces hold, and the run certified its shell.
    pub valid: bool,
    /// The first problem found, if any (`None` with `valid = false`: the claims hold, but
    /// the run certified nothing).
    pub problem: Option<String>,
}

impl ShellVerdict {
    /// The message of a certificate that does not hold, or `None`.
    pub fn failure(&self) -> Option<String> {
        match (&self.problem, self.valid) {
            (Some(p), _) => Some(format!("the certificate does not hold: {p}")),
            (None, false) => Some("the certificate's run certified nothing".to_string()),
            (None, true) => None,
        }
    }
}

/// Checks that `paths` are the leaves of one bisection tree of the box: no path repeats or
/// is a prefix of another, each node is split along one coordinate, and the leaves' volumes
/// `2^−depth` add up to the box's (Kraft's equality, exact in 2^−100 units).
fn tiles<const N: usize>(paths: &[&str]) -> Result<(), String> {
    let mut seen = HashSet::new();
    let mut split_of: HashMap<&str, u8> = HashMap::new();
    let mut total: u128 = 0;
    for p in paths {
        node_of::<N>(p)?;
        if p.len() > MAX_DEPTH {
            return Err(format!("path {p:?} deeper than {MAX_DEPTH}"));
        }
        if !seen.insert(*p) {
            return Err(format!("leaf {p:?} listed twice"));
        }
        for k in 0..p.len() {
            let dim = p.as_bytes()[k].to_ascii_lowercase();
            match split_of.insert(&p[..k], dim) {
                Some(other) if other != dim => {
                    return Err(format!(
                        "node {:?} split along two coordinates ({} and {})",
                        &p[..k],
                        other as char,
                        dim as char
                    ))
                }
                _ => {}
            }
        }
        total += 1u128 << (MAX_DEPTH - p.len());
    }
    for p in paths {
        if split_of.contains_key(p) {
            return Err(format!("leaf {p:?} is also split"));
        }
    }
    if total != 1u128 << MAX_DEPTH {
        return Err(format!(
            "the leaves cover {:.6} of the box, not all of it",
            total as f64 / (1u128 << MAX_DEPTH) as f64
        ));
    }
    Ok(())
}

/// Re-checks `certificate` on `law` (rebuilt from the file by the caller): the coordinates
/// are the law's, the leaves tile the box, every outside and proven leaf holds again under
/// a fresh evaluation, and `W > c₂` on the faces.
pub fn recheck_law_shell<L: CertifiableLaw<N>, const N: usize, const T: usize>(
    law: &L,
    certificate: &ShellCertificate,
) -> Result<ShellVerdict, AnalysisError> {
    check_triangle::<N, T>()?;
    let s = &certificate.summary.settings;
    s.validate()?;
    let invalid = |leaves: usize, p: String| {
        Ok(ShellVerdict {
            leaves,
            valid: false,
            problem: Some(p),
        })
    };
    if certificate.summary.law != law.law_name() {
        return invalid(
            0,
            format!(
                "made for law {:?}, not {:?}",
                certificate.summary.law,
                law.law_name()
            ),
        );
    }
    let coordinates = law.coordinates();
    let half = half_widths(&coordinates)?;
    if certificate.summary.coordinates.len() != N {
        return invalid(
            0,
            format!(
                "{} coordinates, the law has {N}",
                certificate.summary.coordinates.len()
            ),
        );
    }
    for (c, mine) in certificate.summary.coordinates.iter().zip(&coordinates) {
        let close = (c.half_width - mine.half_width).abs() <= 1e-12 * mine.half_width;
        if c.name != mine.name || !close {
            return invalid(
                0,
                format!(
                    "coordinate {} (half-width {}) is {} (half-width {}) for the rebuilt law",
                    c.name, c.half_width, mine.name, mine.half_width
                ),
            );
        }
    }
    let paths: Vec<&str> = certificate.leaves.iter().map(|l| l.path.as_str()).collect();
    if let Err(p) = tiles::<N>(&paths) {
        return invalid(0, p);
    }
    let (c1, c2) = (s.c1, s.c2);
    let check = || -> Result<Option<String>, String> {
        let problems: Vec<Option<String>> = certificate
            .leaves
            .par_iter()
            .map(|leaf| {
                let node = match node_of::<N>(&leaf.path) {
                    Ok(n) => n,
                    Err(e) => return Some(e),
                };
                let enc = enclose::<L, N, T>(law, &half, &node);
                let holds = match leaf.kind {
                    LeafKind::Outside => enc.decided && (enc.w.lo() > c2 || enc.w.hi() < c1),
                    LeafKind::Proven => enc.smooth && enc.w_dot.hi() < 0.0,
                    LeafKind::Failed | LeafKind::Open => true,
                };
                (!holds).then(|| {
                    format!(
                        "leaf {:?} ({:?}) does not hold again: W in [{:.6e}, {:.6e}], Wdot in [{:.6e}, {:.6e}]",
                        leaf.path,
                        leaf.kind,
                        enc.w.lo(),
                        enc.w.hi(),
                        enc.w_dot.lo(),
                        enc.w_dot.hi()
                    )
                })
            })
            .collect();
        Ok(problems.into_iter().flatten().next())
    };
    let problem = threads_or_all(s.threads, check)?.unwrap_or_else(Some);
    if let Some(p) = problem {
        return invalid(certificate.leaves.len(), p);
    }
    let (faces, _) = threads_or_all(s.threads, || {
        faces_hold::<L, N, T>(law, &half, c2, s.max_depth, s.max_boxes)
    })?;
    if certificate.summary.faces_proven && !faces {
        return invalid(
            certificate.leaves.len(),
            "W > c2 on the faces does not hold again".to_string(),
        );
    }
    let unproven = certificate
        .leaves
        .iter()
        .any(|l| matches!(l.kind, LeafKind::Failed | LeafKind::Open));
    Ok(ShellVerdict {
        leaves: certificate.leaves.len(),
        valid: faces && !unproven && certificate.summary.outcome == CertifyOutcome::Certified,
        problem: None,
    })
}

/// The sampling of [`sample_law_region`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LawRegionSettings {
    /// Samples (1 to 2²⁰).
    pub samples: usize,
    /// Seed of the scrambled Sobol sequence.
    pub seed: u32,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
}

/// One sample of a law's box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LawRegionSample {
    /// The offsets, in the units of the law's coordinates.
    pub offsets: Vec<f64>,
    /// W there.
    pub w: f64,
    /// Ẇ there.
    pub w_dot: f64,
}

/// What [`sample_law_region`] found: sampling evidence, not a proof.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LawRegionResult {
    /// The law.
    pub law: String,
    /// The box.
    pub coordinates: Vec<ShellCoordinate>,
    /// The sampling.
    pub settings: LawRegionSettings,
    /// Samples with `Ẇ ≥ 0` (away from the equilibrium: `W > 0`).
    pub violations: usize,
    /// `violations / samples`.
    pub violation_fraction: f64,
    /// The violating sample of least W (where the sublevel sets stop being safe).
    pub lowest_violation: Option<LawRegionSample>,
    /// The sample of largest `Ẇ / W`.
    pub worst: Option<LawRegionSample>,
    /// The least W on the box's surface (the samples projected radially onto it).
    pub surface_w: f64,
    /// The largest c such that `{W < c}` holds no violation found and lies inside the box
    /// as sampled: the smaller of the lowest violation's W and `surface_w`.
    pub level_set_c: f64,
    /// What bounds the law's smooth region, if the law says.
    pub level_limit: Option<LevelLimit>,
}

/// Scaled coordinates of sample `i`: an Owen-scrambled Sobol point in `[−1, 1)ᴺ`, scramble
/// `⌊i/2¹⁶⌋` of the seed (`sobol_burley` holds 2¹⁶ points per scramble).
fn sobol_point<const N: usize>(i: usize, seed: u32) -> [f64; N] {
    let block = (i >> 16) as u32;
    let index = (i & 0xffff) as u32;
    let seed = seed ^ block.wrapping_mul(0x9e37_79b9);
    std::array::from_fn(|d| 2.0 * f64::from(sobol_burley::sample(index, d as u32, seed)) - 1.0)
}

/// Samples W and Ẇ over `law`'s box (`verify region` for a law with the capability): the
/// violations of `Ẇ < 0`, the worst, and the largest sublevel set with none found.
pub fn sample_law_region<L: CertifiableLaw<N>, const N: usize>(
    law: &L,
    settings: &LawRegionSettings,
) -> Result<LawRegionResult, AnalysisError> {
    if settings.samples == 0 || settings.samples > 1 << 20 {
        return Err(AnalysisError::invalid_input(
            "samples",
            settings.samples as f64,
            "must be between 1 and 1048576",
        ));
    }
    if N > 256 {
        return Err(AnalysisError::invalid_input(
            "region dimension",
            N as f64,
            "must be at most 256 (the Sobol sequence's dimensions)",
        ));
    }
    let coordinates = law.coordinates();
    let half = half_widths(&coordinates)?;
    let sample = |s: &[f64; N]| -> LawRegionSample {
        let e: [f64; N] = std::array::from_fn(|j| half[j] * s[j]);
        let [w, w_dot] = law.lyapunov_and_rate::<f64>(&e);
        LawRegionSample {
            offsets: e.to_vec(),
            w,
            w_dot,
        }
    };
    let surface = |s: &[f64; N]| -> f64 {
        let m = s.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if m == 0.0 {
            return f64::INFINITY;
        }
        let e: [f64; N] = std::array::from_fn(|j| half[j] * s[j] / m);
        law.lyapunov::<f64>(&e)
    };
    let run = || {
        let points: Vec<(LawRegionSample, f64)> = (0..settings.samples)
            .into_par_iter()
            .map(|i| {
                let s = sobol_point::<N>(i, settings.seed);
                (sample(&s), surface(&s))
            })
            .collect();
        points
    };
    let points = threads_or_all(settings.threads, run)?;
    let violating = |p: &LawRegionSample| p.w > 0.0 && (p.w_dot >= 0.0 || p.w_dot.is_nan());
    let violations = points.iter().filter(|(p, _)| violating(p)).count();
    let lowest_violation = points
        .iter()
        .filter(|(p, _)| violating(p))
        .min_by(|a, b| a.0.w.total_cmp(&b.0.w))
        .map(|(p, _)| p.clone());
    let worst = points
        .iter()
        .filter(|(p, _)| p.w > 0.0)
        .max_by(|a, b| (a.0.w_dot / a.0.w).total_cmp(&(b.0.w_dot / b.0.w)))
        .map(|(p, _)| p.clone());
    let surface_w = points.iter().map(|(_, s)| *s).fold(f64::INFINITY, f64::min);
    let level_set_c = lowest_violation
        .as_ref()
        .map_or(surface_w, |p| p.w.min(surface_w));
    Ok(LawRegionResult {
        law: law.law_name().to_string(),
        coordinates: coordinates.to_vec(),
        settings: *settings,
        violations,
        violation_fraction: violations as f64 / settings.samples as f64,
        lowest_violation,
        worst,
        surface_w,
        level_set_c,
        level_limit: law.largest_level(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A damped oscillator `ẋ = y, ẏ = −x − y + a x³` with `W = 1.5 x² + x y + y²`: along
    /// the linear part `Ẇ = −(x² + y²)` (the Lyapunov equation's solution for Q = I), and
    /// the cubic adds `a x³ (x + 2y)`, which wins far enough out: a closed form for where the
    /// certificate must fail.
    struct Oscillator {
        a: f64,
        half: f64,
    }

    impl CertifiableLaw<2> for Oscillator {
        fn law_name(&self) -> &'static str {
            "oscillator"
        }
        fn coordinates(&self) -> [ShellCoordinate; 2] {
            ["x", "y"].map(|n| ShellCoordinate {
                name: n.into(),
                half_width: self.half,
            })
        }
        fn lyapunov_and_rate<D: LawScalar>(&self, e: &[D; 2]) -> [D; 2] {
            let [x, y] = *e;
            let w = x * x * 1.5 + x * y + y * y;
            let xd = y;
            let yd = -x - y + x.powi(3) * self.a;
            // ∇W · f
            let w_dot = (x * 3.0 + y) * xd + (x + y * 2.0) * yd;
            [w, w_dot]
        }
    }

    fn settings(c1: f64, c2: f64) -> ShellSettings {
        ShellSettings {
            c1,
            c2,
            max_boxes: 200_000,
            max_depth: 40,
            threads: Some(1),
        }
    }

    #[test]
    fn the_linear_oscillator_is_certified_and_the_certificate_rechecks() {
        // W's smallest value on the faces of [−2, 2]² is 1/(P⁻¹)_ii·4 with
        // P = [[1.5, .5], [.5, 1]], P⁻¹ = [[0.8, −0.4], [−0.4, 1.2]]: 4/1.2 = 3.33 > c₂ = 3.
        let law = Oscillator { a: 0.0, half: 2.0 };
        let cert = certify_law_shell::<_, 2, 3>(&law, &settings(0.03, 3.0)).unwrap();
        assert_eq!(
            cert.summary.outcome,
            CertifyOutcome::Certified,
            "{:?}",
            cert.summary.failure()
        );
        assert!(cert.summary.faces_proven);
        assert_eq!(cert.summary.leaves_failed + cert.summary.leaves_open, 0);
        let v = recheck_law_shell::<_, 2, 3>(&law, &cert).unwrap();
        assert!(v.valid, "{v:?}");
        // A file with one leaf removed no longer tiles the box.
        let mut cut = cert.clone();
        cut.leaves.pop();
        let v = recheck_law_shell::<_, 2, 3>(&law, &cut).unwrap();
        assert!(!v.valid && v.problem.unwrap().contains("cover"));
        // A proven leaf re-checked on another law (a destabilising cubic) fails again.
        let other = Oscillator { a: 50.0, half: 2.0 };
        let v = recheck_law_shell::<_, 2, 3>(&other, &cert).unwrap();
        assert!(!v.valid && v.problem.unwrap().contains("does not hold again"));
    }

    #[test]
    fn a_shell_beyond_the_faces_is_not_certified() {
        // c₂ = 4 > 3.33: {W ≤ c₂} leaves the box, and the face check says so.
        let law = Oscillator { a: 0.0, half: 2.0 };
        let cert = certify_law_shell::<_, 2, 3>(&law, &settings(0.04, 4.0)).unwrap();
        assert!(!cert.summary.faces_proven);
        assert_eq!(cert.summary.outcome, CertifyOutcome::NotCertified);
    }

    #[test]
    fn a_true_increase_is_found_and_named_a_violation() {
        // With a = 1, at y = 0: Ẇ = −x² + x⁴ > 0 for |x| > 1, where W = 1.5 x² > 1.5.
        let law = Oscillator { a: 1.0, half: 2.0 };
        let cert = certify_law_shell::<_, 2, 3>(&law, &settings(0.03, 3.0)).unwrap();
        assert_eq!(cert.summary.outcome, CertifyOutcome::NotCertified);
        let worst = &cert.summary.failed[0];
        assert_eq!(worst.obstruction, ShellObstruction::Violation);
        // The centre's Ẇ is the f64 evaluation of the same function.
        let [_, wd] = law.lyapunov_and_rate::<f64>(&[worst.center[0], worst.center[1]]);
        assert_eq!(wd, worst.center_w_dot);
        assert!(wd > 0.0);
        // Below the first increase it is certified: with P's eigenvalues 0.691 and 1.809,
        // W ≤ 0.3 gives |e|² ≤ 0.3/0.691 = 0.434, and |x³(x + 2y)| ≤ √5 |e|⁴ < |e|² there
        // (√5 · 0.434 < 1), so Ẇ < 0 on the whole shell.
        let small = certify_law_shell::<_, 2, 3>(&law, &settings(0.01, 0.3)).unwrap();
        assert_eq!(
            small.summary.outcome,
            CertifyOutcome::Certified,
            "{:?}",
            small.summary.failure()
        );
    }

    #[test]
    fn the_enclosures_contain_the_point_values() {
        let law = Oscillator { a: 1.0, half: 2.0 };
        let node = node_of::<2>("aBaA").unwrap();
        let enc = enclose::<_, 2, 3>(&law, &[2.0, 2.0], &node);
        for i in 0..=10 {
            for k in 0..=10 {
                let s = [
                    node.lo[0] + (node.hi[0] - node.lo[0]) * i as f64 / 10.0,
                    node.lo[1] + (node.hi[1] - node.lo[1]) * k as f64 / 10.0,
                ];
                let [w, wd] = law.lyapunov_and_rate::<f64>(&[2.0 * s[0], 2.0 * s[1]]);
                assert!(enc.w.contains(w) && enc.w_dot.contains(wd), "{s:?}");
            }
        }
        // W's Taylor form is exact for a quadratic: the enclosure is the range itself up
        // to rounding and the cross term's dependency.
        assert!(enc.w.width() < 2.0 * (w_range(&law, &node) + 1e-9));
    }

    fn w_range(law: &Oscillator, node: &Node<2>) -> f64 {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for i in 0..=50 {
            for k in 0..=50 {
                let s = [
                    node.lo[0] + (node.hi[0] - node.lo[0]) * i as f64 / 50.0,
                    node.lo[1] + (node.hi[1] - node.lo[1]) * k as f64 / 50.0,
                ];
                let [w, _] = law.lyapunov_and_rate::<f64>(&[2.0 * s[0], 2.0 * s[1]]);
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        hi - lo
    }

    #[test]
    fn sampling_finds_the_oscillators_increase_where_the_closed_form_puts_it() {
        // a = 1: along y = 0, Ẇ = x⁴ − x² > 0 for |x| > 1 (W = 1.5 x² > 1.5), and the
        // certificate proved Ẇ < 0 on W ≤ 0.3: the lowest violation lies between.
        let law = Oscillator { a: 1.0, half: 2.0 };
        let settings = LawRegionSettings {
            samples: 4096,
            seed: 0,
            threads: Some(1),
        };
        let r = sample_law_region::<_, 2>(&law, &settings).unwrap();
        assert!(r.violations > 0);
        let low = r.lowest_violation.as_ref().unwrap();
        assert!(low.w > 0.3 && low.w <= 1.5 + 0.05, "{low:?}");
        assert!(low.w_dot >= 0.0);
        assert!(r.level_set_c <= low.w && r.level_set_c > 0.3);
        // Without the cubic nothing increases; the level is the surface's, 4/1.2 = 3.33.
        let linear = Oscillator { a: 0.0, half: 2.0 };
        let r = sample_law_region::<_, 2>(&linear, &settings).unwrap();
        assert_eq!(r.violations, 0);
        assert!(
            (r.level_set_c - 4.0 / 1.2).abs() < 0.01,
            "{}",
            r.level_set_c
        );
        let bad = LawRegionSettings {
            samples: 0,
            ..settings
        };
        assert!(sample_law_region::<_, 2>(&linear, &bad)
            .unwrap_err()
            .to_string()
            .contains("samples"));
    }

    #[test]
    fn paths_that_do_not_tile_are_named() {
        assert!(tiles::<2>(&["a", "A"]).is_ok());
        assert!(tiles::<2>(&["ab", "aB", "A"]).is_ok());
        assert!(tiles::<2>(&["a", "A", "A"]).unwrap_err().contains("twice"));
        assert!(tiles::<2>(&["ab", "aA", "A"])
            .unwrap_err()
            .contains("two coordinates"));
        assert!(tiles::<2>(&["a", "ab", "aB", "A"])
            .unwrap_err()
            .contains("also split"));
        assert!(tiles::<2>(&["a"]).unwrap_err().contains("cover"));
        assert!(tiles::<2>(&["c"]).unwrap_err().contains("coordinate 2"));
    }
}
