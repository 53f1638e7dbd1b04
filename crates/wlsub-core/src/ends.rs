//! How an open curve ends: extrapolated, clamped to its data, or through its end points.
//!
//! The coarse points of an open polygon of `N` points sit at parameters `0, …, N-1`. Every end
//! condition keeps the scheme's own new points inside; they differ at the ends:
//!
//! - [`Ends::Extrapolate`] keeps the new points of parameter in `[-1/2, N-1/2]` of the polygon
//!   each step refines, the windows that would run past an end shifted inward
//!   ([`crate::curve`]). For even `b` or an odd window the curve covers `[-1/2, N-1/2]` of the
//!   control polygon in the limit. For odd `b` with an even window, whose steps keep the points
//!   at `±1/2` themselves, each level reaches half of its spacing further: the limit is
//!   `[-1/2 - e, N-1/2 + e]` with `e = 1/(2(b-1))` (`[-3/4, N-1/4]` for `b = 3`).
//! - [`Ends::Clamp`] evaluates the same fits only inside the data: it keeps the new points of
//!   parameter in `[0, N-1]` (in level-0 units, at every level). The first point of level `k`
//!   lies within `b^{-k}` of the end, so the curve reaches `[0, N-1]` as the level grows.
//! - [`Ends::Interpolate`] keeps the new points of parameter in the open interval `(0, N-1)` and
//!   adds the end points themselves at every level. The windows at the ends hold the end point
//!   with an infinite weight (the fit is constrained to pass through it, the limit the fit
//!   already takes for `1/d` at `d = 0`), at its true parameter: after the first level the
//!   end point lies a fraction `g ∈ (0, 1]` of a spacing before the first regular point, and
//!   the end window's nodes are `-g, 0, 1, …, m-2`. Every fit of degree `p` evaluated at true
//!   parameters reproduces polynomials of degree `≤ p`, so the refined curve passes exactly
//!   through the first and last control points and still reproduces them.
//!
//! Parameters are tracked exactly in quanta of `1/(2b)` of the current spacing (the new points'
//! offsets `x_α` are multiples of it).

use std::fmt;
use std::str::FromStr;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::basis::Basis;
use crate::error::{SchemeError, quote};
use crate::layout::{Axis, open_layout_range};
use crate::robust::Robust;
use crate::scheme::SchemeParams;
use crate::scheme::{Scheme, Warning};
use crate::sweep::CurvePlan;
use crate::weight::WeightValue;
use crate::window::Window;

/// How an open curve ends (closed curves have no ends).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ends {
    /// The one-sided end fits extrapolated half a span past the end points (the default).
    #[default]
    Extrapolate,
    /// The same fits, evaluated only inside the data: points in `[0, N-1]`.
    Clamp,
    /// Through the end points: the end fits constrained to them.
    Interpolate,
}

impl Ends {
    /// Every end condition, in the order a menu lists them.
    pub const ALL: [Ends; 3] = [Ends::Extrapolate, Ends::Clamp, Ends::Interpolate];

    /// Its name on the command line and in files.
    pub const fn name(self) -> &'static str {
        match self {
            Ends::Extrapolate => "extrapolate",
            Ends::Clamp => "clamp",
            Ends::Interpolate => "interpolate",
        }
    }
}

impl fmt::Display for Ends {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Ends {
    type Err = SchemeError;

    /// Parses `extrapolate`, `clamp` or `interpolate`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase();
        Ends::ALL
            .into_iter()
            .find(|e| e.name() == t)
            .ok_or_else(|| {
                SchemeError::InvalidParameter(format!(
                    "unknown end condition {} (expected extrapolate, clamp or interpolate)",
                    quote(&t)
                ))
            })
    }
}

/// One end of a level's polygon.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct EndSide {
    /// The distance of the curve's end parameter before the first (after the last) regular
    /// point, in quanta `1/(2b)` of the current spacing.
    pub gap: i64,
    /// The end point is a separate first (last) point, not one of the regular points.
    pub node: bool,
}

/// What a refinement step needs to know about the ends of the polygon it refines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct EndState {
    pub ends: Ends,
    pub lo: EndSide,
    pub hi: EndSide,
}

impl EndState {
    /// The state of the control polygon: the regular points run from end to end.
    pub fn start(ends: Ends) -> Self {
        EndState {
            ends,
            lo: EndSide::default(),
            hi: EndSide::default(),
        }
    }
}

/// An end window of [`Ends::Interpolate`]: stored points `start..start + m` at `positions`
/// (quanta from the first regular point), the point `constrained` held exactly, evaluated at
/// `at`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct EndFit {
    pub start: usize,
    pub positions: Vec<i64>,
    pub constrained: usize,
    pub at: i64,
}

impl EndFit {
    /// The fit evaluates at its constrained node: the rule is that node's value.
    pub fn is_copy(&self) -> bool {
        self.positions[self.constrained] == self.at
    }
}

/// The weight that holds a node exactly: a singular weight of an order above any weight
/// function's own (at most 2), so that the fit passes through it first.
const HOLD: WeightValue = WeightValue::Singular {
    order: 4,
    scale: 1.0,
};

/// The fit of an end window: design matrix, weights and the basis at the evaluation point.
pub(crate) fn end_fit_problem(
    params: &SchemeParams,
    basis: &Basis,
    fit: &EndFit,
    level: u32,
) -> (DMatrix<f64>, Vec<WeightValue>, DVector<f64>) {
    let q = 2.0 * params.arity as f64;
    let pos: Vec<f64> = fit.positions.iter().map(|&p| p as f64 / q).collect();
    let (lo, hi) = (pos[0], pos[pos.len() - 1]);
    let centre = 0.5 * (lo + hi);
    let h = (0.5 * (hi - lo)).max(f64::MIN_POSITIVE);
    let x = fit.at as f64 / q;
    let mut row = Vec::with_capacity(basis.dimension());
    let mut design = DMatrix::zeros(pos.len(), basis.dimension());
    for (i, &t) in pos.iter().enumerate() {
        basis.eval_into(t - centre, h, level, params.arity, &mut row);
        for (j, v) in row.iter().enumerate() {
            design[(i, j)] = *v;
        }
    }
    let weights = pos
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            if i == fit.constrained {
                HOLD
            } else {
                params.weight.value(x - t, level)
            }
        })
        .collect();
    basis.eval_into(x - centre, h, level, params.arity, &mut row);
    (design, weights, DVector::from_vec(row))
}

/// Where new point `(i, α)` sits: in quanta from the first regular point.
fn quanta(window: Window, arity: usize, i: i64, alpha: usize) -> i64 {
    let (num, _) = window.offset_fraction(arity, alpha);
    2 * arity as i64 * i + num
}

/// The layout of one step of an open polygon of `n` stored points under `state`, and the state
/// of the polygon it makes.
pub(crate) fn open_axis(
    window: Window,
    arity: usize,
    n: usize,
    state: EndState,
) -> (Axis, EndState) {
    match state.ends {
        Ends::Extrapolate => (Axis::new(window, arity, n, false), state),
        Ends::Clamp | Ends::Interpolate => kept_axis(window, arity, n, state),
    }
}

fn kept_axis(window: Window, arity: usize, n: usize, state: EndState) -> (Axis, EndState) {
    let interpolate = state.ends == Ends::Interpolate;
    let m = window.len();
    let first = window.first();
    let b = arity as i64;
    let q = 2 * b;
    let inner = usize::from(state.lo.node);
    let ng = n - inner - usize::from(state.hi.node);
    let ngi = ng as i64;
    let lo_end = -state.lo.gap;
    let hi_end = q * (ngi - 1) + state.hi.gap;
    let keeps = |u: i64| {
        if interpolate {
            u > lo_end && u < hi_end
        } else {
            u >= lo_end && u <= hi_end
        }
    };
    // Stored point `j` in quanta from the first regular point.
    let position = |j: usize| -> i64 {
        if state.lo.node && j == 0 {
            lo_end
        } else if state.hi.node && j == n - 1 {
            hi_end
        } else {
            q * (j as i64 - inner as i64)
        }
    };
    let mut classes: Vec<(usize, i64)> = (0..arity).map(|a| (a, 0)).collect();
    let mut fits: Vec<EndFit> = Vec::new();
    let anchor_lo = -first;
    let anchor_hi = ngi - 1 - (first + m as i64 - 1);
    let groups = (ngi - m as i64 + 1).max(0) as usize;
    let mut head = Vec::new();
    let mut tail = Vec::new();
    let mut end_fit = |fit: EndFit| -> usize {
        let c = match fits.iter().position(|f| *f == fit) {
            Some(c) => c,
            None => {
                fits.push(fit);
                fits.len() - 1
            }
        };
        arity + c
    };
    if interpolate {
        let copy = EndFit {
            start: 0,
            positions: (0..m).map(position).collect(),
            constrained: 0,
            at: lo_end,
        };
        head.push((0, end_fit(copy)));
    }
    let (lo_i, hi_i) = open_layout_range(window, ng);
    let candidates =
        (lo_i - 2..anchor_lo.min(anchor_hi + 1)).chain((anchor_hi + 1).max(anchor_lo)..=hi_i + 2);
    // The first and last kept positions at each end.
    let mut head_u: Option<(i64, i64)> = None;
    let mut tail_u: Option<(i64, i64)> = None;
    for i in candidates {
        for alpha in 0..arity {
            let u = quanta(window, arity, i, alpha);
            if !keeps(u) {
                continue;
            }
            let low = i < anchor_lo;
            let seen = if low { &mut head_u } else { &mut tail_u };
            *seen = Some(seen.map_or((u, u), |(f, _)| (f, u)));
            let entry = if interpolate {
                let start = if low { 0 } else { n - m };
                let fit = EndFit {
                    start,
                    positions: (start..start + m).map(position).collect(),
                    constrained: if low { 0 } else { m - 1 },
                    at: u,
                };
                (start, end_fit(fit))
            } else {
                let anchor = i.clamp(anchor_lo, anchor_hi);
                let shift = i - anchor;
                let class = match classes.iter().position(|&c| c == (alpha, shift)) {
                    Some(c) => c,
                    None => {
                        classes.push((alpha, shift));
                        classes.len() - 1
                    }
                };
                ((anchor + first) as usize, class)
            };
            if low {
                head.push(entry);
            } else {
                tail.push(entry);
            }
        }
    }
    if interpolate {
        let copy = EndFit {
            start: n - m,
            positions: (n - m..n).map(position).collect(),
            constrained: m - 1,
            at: hi_end,
        };
        tail.push((n - m, end_fit(copy)));
    }
    // The first and last regular points of the new polygon (the interior keeps all its points).
    let interior = (groups > 0).then(|| {
        (
            quanta(window, arity, anchor_lo, 0),
            quanta(window, arity, anchor_hi, arity - 1),
        )
    });
    let first_u = head_u
        .map(|h| h.0)
        .or(interior.map(|r| r.0))
        .or(tail_u.map(|t| t.0))
        .unwrap_or(lo_end);
    let last_u = tail_u
        .map(|t| t.1)
        .or(interior.map(|r| r.1))
        .or(head_u.map(|h| h.1))
        .unwrap_or(hi_end);
    let next = EndState {
        ends: state.ends,
        lo: EndSide {
            gap: b * (first_u - lo_end),
            node: interpolate,
        },
        hi: EndSide {
            gap: b * (hi_end - last_u),
            node: interpolate,
        },
    };
    let axis = Axis::from_ends(window, arity, n, inner, groups, head, tail, classes, fits);
    (axis, next)
}

/// The rule of one new point at the start of an open polygon (the end mirrors it).
#[derive(Clone, Debug, PartialEq)]
pub struct EndRule {
    /// The refinement step, from 1 (the first makes level 1 from the control points).
    pub step: u32,
    /// The new point's index in its polygon.
    pub point: usize,
    /// Its parameter, in spacings of the step's coarse polygon from its first point.
    pub parameter: f64,
    /// The coarse points it reads, from the first.
    pub window: Vec<usize>,
    /// The parameters of those points, in the units of `parameter` (from the window's first
    /// point). Evenly spaced `0, 1, 2, …` but where an end condition placed points unevenly:
    /// an interpolating end keeps its end point and adds one a quarter step in, so the second
    /// step's end windows sit at `0, ½, 3/2, …`.
    pub nodes: Vec<f64>,
    /// Their weights.
    pub weights: Vec<f64>,
}

/// The rules of the new points before the interior of the first `steps` refinement steps of an
/// open polygon, starting at level `level` ([`Ends`] says where they differ).
pub fn end_rules(scheme: &Scheme, level: u32, steps: u32) -> Result<Vec<EndRule>, SchemeError> {
    let window = scheme.window();
    let m = window.len();
    let q = 2.0 * scheme.arity() as f64;
    let mut n = 4 * m + 4;
    let mut state = EndState::start(scheme.params().ends);
    let mut out = Vec::new();
    for step in 0..steps {
        let Some(at) = level.checked_add(step) else {
            break;
        };
        let (plan, next) = CurvePlan::with_ends(scheme, at, n, false, Robust::None, state)?;
        let ax = &plan.axis;
        for k in 0..ax.fast_start {
            let (start, class) = ax.point(k);
            let start = start.max(0) as usize;
            let (parameter, nodes) = if class < ax.classes.len() {
                let (alpha, shift) = ax.classes[class];
                let parameter =
                    (start as i64 - window.first() + shift) as f64 + window.offset(ax.arity, alpha);
                (parameter, (0..m).map(|j| (start + j) as f64).collect())
            } else {
                let fit = &ax.fits[class - ax.classes.len()];
                let first = fit.positions[0];
                let nodes = fit
                    .positions
                    .iter()
                    .map(|&x| (x - first) as f64 / q)
                    .collect();
                ((fit.at - first) as f64 / q, nodes)
            };
            out.push(EndRule {
                step: step + 1,
                point: k,
                parameter,
                window: (start..start + m).collect(),
                nodes,
                weights: plan.rule(class).to_vec(),
            });
        }
        n = plan.out_len();
        state = next;
    }
    Ok(out)
}

/// What a refinement of `levels` steps from `start` says of the rules it applies, once each
/// and at most eight, in the order of the levels: badly conditioned fits, negative weights (of
/// an open polygon's end rules too), interpolated nodes; the exact fractions that `mask`
/// prints and a refinement never uses are left out.
pub fn applied_warnings(scheme: &Scheme, start: u32, levels: u32, open: bool) -> Vec<String> {
    // An open curve's end rules too: their windows reach where the interior ones do not.
    let ends = if open {
        end_warnings(scheme, start, levels).unwrap_or_default()
    } else {
        Vec::new()
    };
    let mut said = Vec::new();
    for level in start..start.saturating_add(levels) {
        let Ok(rules) = scheme.rules(level) else {
            break;
        };
        let applied = rules.warnings.iter().chain(ends.iter().filter(
            |w| matches!(w, Warning::NegativeEndWeights { level: l, .. } if *l == rules.level),
        ));
        for w in applied {
            say_applied(&mut said, w);
        }
    }
    said
}

/// Adds what `w` says to `said` as a refinement says it: once, at most eight in all, and not
/// the exact fractions that `mask` prints and a refinement never uses.
pub(crate) fn say_applied(said: &mut Vec<String>, w: &Warning) {
    if matches!(w, Warning::ExactSkipped { .. }) || said.len() >= 8 {
        return;
    }
    let text = w.to_string();
    if !said.contains(&text) {
        said.push(text);
    }
}

/// What the end rules of the first `steps` refinement steps of an open polygon from `level`
/// warn of: negative weights in a shifted or constrained end window, each level once (the
/// interior rules' warnings are [`crate::scheme::CurveRules::warnings`]).
pub fn end_warnings(scheme: &Scheme, level: u32, steps: u32) -> Result<Vec<Warning>, SchemeError> {
    let window = scheme.window();
    let params = scheme.params();
    let mut n = 4 * window.len() + 4;
    let mut state = EndState::start(params.ends);
    let mut out = Vec::new();
    let mut push = |w: Warning| {
        if !out.contains(&w) {
            out.push(w);
        }
    };
    for step in 0..steps {
        let Some(at) = level.checked_add(step) else {
            break;
        };
        let (plan, next) = CurvePlan::with_ends(scheme, at, n, false, Robust::None, state)?;
        let rules_level = scheme.rules(at)?.level;
        let ax = &plan.axis;
        for &(alpha, shift) in ax.classes.iter().filter(|c| c.1 != 0) {
            let x = window.offset(ax.arity, alpha) + shift as f64;
            let mut warnings = Vec::new();
            crate::scheme::curve_rule(params, rules_level, x, None, &mut warnings)?;
            for w in warnings {
                if let Warning::NegativeWeights { level, fit } = w {
                    push(Warning::NegativeEndWeights { level, fit });
                }
            }
        }
        for fit in ax.fits.iter().filter(|f| !f.is_copy()) {
            let (design, kernel, eval) = end_fit_problem(params, &params.basis, fit, rules_level);
            if let Ok(rule) = crate::fit::solve_rule(&design, &kernel, &eval)
                && let Some(fit) = rule.negative_weights
            {
                push(Warning::NegativeEndWeights {
                    level: rules_level,
                    fit,
                });
            }
        }
        n = plan.out_len();
        state = next;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::{RefineOptions, refine_curve, refine_curve_levels};
    use crate::local::CurveRefinement;
    use crate::weight::Weight;
    use crate::window::WindowKind;

    /// Odd and even windows, b = 2 and 3, ν = 1 and 2, degrees 1 to 3, LS and `1/d`.
    fn schemes(ends: Ends) -> Vec<Scheme> {
        let mut out = Vec::new();
        for window in [WindowKind::Odd, WindowKind::Even] {
            for arity in [2, 3] {
                for nu in [1, 2] {
                    for degree in 1..=3 {
                        for weight in [Weight::Uniform, Weight::Inverse { power: 1.0 }] {
                            let p = SchemeParams::default()
                                .with_window(window)
                                .with_arity(arity)
                                .with_nu(nu)
                                .with_degree(degree)
                                .with_weight(weight)
                                .with_ends(ends);
                            if let Ok(s) = Scheme::new(p) {
                                out.push(s);
                            }
                        }
                    }
                }
            }
        }
        assert!(out.len() > 30);
        out
    }

    fn bits(v: &[[f64; 2]]) -> Vec<[u64; 2]> {
        v.iter().map(|p| p.map(f64::to_bits)).collect()
    }

    #[test]
    fn end_rules_say_how_each_condition_starts() {
        let rules = |ends| {
            let s = Scheme::new(SchemeParams::default().with_ends(ends)).expect("scheme");
            end_rules(&s, 0, 1).expect("rules")
        };
        // LS ν = 1: the first point at -1/4 extrapolates the fit of points 0, 1, 2:
        // the line is the mean 1/3 (f0 + f1 + f2) plus (t - 1) times the slope (f2 - f0)/2, at
        // t = -1/4: (1/3 + 5/8, 1/3, 1/3 - 5/8) = (23/24, 8/24, -7/24).
        let e = rules(Ends::Extrapolate);
        assert_eq!(e.len(), 2);
        assert!((e[0].parameter + 0.25).abs() < 1e-15 && e[0].window == vec![0, 1, 2]);
        for (w, x) in e[0]
            .weights
            .iter()
            .zip([23.0 / 24.0, 1.0 / 3.0, -7.0 / 24.0])
        {
            assert!((w - x).abs() < 1e-14, "{:?}", e[0].weights);
        }
        // Clamped: the point at -1/4 is gone; the first is at 1/4 by the same window.
        let c = rules(Ends::Clamp);
        assert_eq!(c.len(), 1);
        assert!((c[0].parameter - 0.25).abs() < 1e-15);
        // Interpolating: the end point itself, then the line through point 0 that fits points
        // 1, 2 best, at 1/4: f0 + t·s with s = (f1 - f0 + 2 (f2 - f0)) / 5, so
        // (1 - 3/20, 1/20, 1/10).
        let i = rules(Ends::Interpolate);
        assert_eq!(i.len(), 2);
        assert_eq!(i[0].weights, vec![1.0, 0.0, 0.0]);
        assert_eq!(i[0].parameter, 0.0);
        for (w, x) in i[1].weights.iter().zip([0.85, 0.05, 0.1]) {
            assert!((w - x).abs() < 1e-14, "{:?}", i[1].weights);
        }
    }

    #[test]
    fn names_parse_and_print() {
        for e in Ends::ALL {
            assert_eq!(e.to_string().parse::<Ends>().ok(), Some(e));
        }
        assert_eq!(
            " Interpolate ".parse::<Ends>().ok(),
            Some(Ends::Interpolate)
        );
        let e = "free\nx".parse::<Ends>().err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("unknown end condition 'free\\nx' (expected extrapolate, clamp or interpolate)")
        );
    }

    #[test]
    fn interpolating_ends_pass_through_the_end_points_and_reproduce_polynomials() {
        for scheme in schemes(Ends::Interpolate) {
            let p = scheme.params().basis.degree().unwrap_or(1);
            // y = f(x) of degree p, sampled at x = 0, …, N-1; the fit reproduces x = t, so
            // every refined point lies on the graph whatever its parameter.
            let f = |x: f64| (0..=p).fold(0.0, |acc, j| acc * x + [0.5, -1.25, 0.75, 2.0][j]);
            let n = scheme.window().len() + 2;
            let pts: Vec<[f64; 2]> = (0..n).map(|i| [i as f64, f(i as f64)]).collect();
            for levels in 1..=4 {
                let out =
                    refine_curve(&scheme, &pts, &RefineOptions::default().with_levels(levels))
                        .expect("refine");
                let what = format!("{} at {levels} levels", scheme.params().describe());
                assert_eq!(bits(&out[..1]), bits(&pts[..1]), "{what}");
                assert_eq!(bits(&out[out.len() - 1..]), bits(&pts[n - 1..]), "{what}");
                let mut last = -1.0;
                for q in &out {
                    assert!(
                        q[0] > last - 1e-12 && q[0] <= (n - 1) as f64 + 1e-12,
                        "{what}"
                    );
                    assert!(
                        (q[1] - f(q[0])).abs() < 1e-8 * (1.0 + f(q[0]).abs()),
                        "{what}: {q:?}"
                    );
                    last = q[0];
                }
            }
        }
    }

    #[test]
    fn the_fewest_points_interpolate_too() {
        for scheme in schemes(Ends::Interpolate) {
            let n = scheme.window().len();
            let pts: Vec<[f64; 2]> = (0..n).map(|i| [i as f64, (i * i) as f64 * 0.1]).collect();
            let out = refine_curve(&scheme, &pts, &RefineOptions::default().with_levels(3))
                .expect("refine");
            assert_eq!(
                bits(&[out[0], out[out.len() - 1]]),
                bits(&[pts[0], pts[n - 1]])
            );
        }
    }

    #[test]
    fn clamped_points_stay_inside_and_reach_the_ends() {
        for scheme in schemes(Ends::Clamp) {
            let n = scheme.window().len() + 3;
            let pts: Vec<[f64; 2]> = (0..n).map(|i| [i as f64, (i % 3) as f64]).collect();
            let mut firsts = Vec::new();
            for levels in 1..=6 {
                let out =
                    refine_curve(&scheme, &pts, &RefineOptions::default().with_levels(levels))
                        .expect("refine");
                let b = scheme.arity() as f64;
                let what = format!("{} at {levels} levels", scheme.params().describe());
                // Degree ≥ 1 reproduces x = t: the x coordinates are the parameters.
                for q in &out {
                    assert!(
                        q[0] >= -1e-12 && q[0] <= (n - 1) as f64 + 1e-12,
                        "{what}: {q:?}"
                    );
                }
                // Within one spacing of level `levels` of each end.
                let h = b.powi(-(levels as i32));
                assert!(out[0][0] < h + 1e-12, "{what}: {:?}", out[0]);
                assert!(out[out.len() - 1][0] > (n - 1) as f64 - h - 1e-12, "{what}");
                firsts.push(out[0][0]);
            }
            assert!(firsts[5] < 0.01, "{firsts:?}");
        }
    }

    #[test]
    fn clamped_binary_dual_ends_halve_each_level() {
        // LS ν = 1, b = 2: new points at i ± 1/4 of each level's spacing, so the first point
        // kept inside [0, N-1] is at 1/4, 1/8, 1/16, … (2^{-(L+1)}).
        let s = Scheme::new(SchemeParams::default().with_ends(Ends::Clamp)).expect("scheme");
        let pts: Vec<[f64; 2]> = (0..6).map(|i| [i as f64, 0.0]).collect();
        for levels in 1..=8u32 {
            let out = refine_curve(&s, &pts, &RefineOptions::default().with_levels(levels))
                .expect("refine");
            let h = 0.5f64.powi(levels as i32 + 1);
            assert!((out[0][0] - h).abs() < 1e-14, "{levels}: {:?}", out[0]);
            assert!((out[out.len() - 1][0] - (5.0 - h)).abs() < 1e-14);
            // Spacing 2^-L from 2^-(L+1) to 5 - 2^-(L+1).
            assert_eq!(out.len(), 5 * (1 << levels));
        }
    }

    #[test]
    fn clamp_and_extrapolate_agree_inside() {
        let params = SchemeParams::default()
            .with_nu(2)
            .with_weight(Weight::Inverse { power: 1.0 });
        let e = Scheme::new(params.clone()).expect("scheme");
        let c = Scheme::new(params.with_ends(Ends::Clamp)).expect("scheme");
        let pts: Vec<[f64; 2]> = (0..9).map(|i| [i as f64, ((i * 7) % 5) as f64]).collect();
        let opts = RefineOptions::default().with_levels(1);
        let a = refine_curve(&e, &pts, &opts).expect("refine");
        let b = refine_curve(&c, &pts, &opts).expect("refine");
        // One step: extrapolate has 18 points at -1/4 … 8 + 1/4; clamp drops the two outside.
        assert_eq!(b.len(), 16);
        assert_eq!(bits(&a[1..17]), bits(&b));
    }

    #[test]
    fn every_path_gives_the_same_bits() {
        for ends in Ends::ALL {
            for scheme in schemes(ends) {
                let n = scheme.window().len() + 4;
                let pts: Vec<[f64; 2]> = (0..n)
                    .map(|i| [i as f64 * 0.7, ((i * 5) % 7) as f64])
                    .collect();
                let opts = RefineOptions::default().with_levels(4);
                let levels = refine_curve_levels(&scheme, &pts, &opts).expect("levels");
                let chained = refine_curve(&scheme, &pts, &opts).expect("refine");
                let last = &levels[levels.len() - 1];
                assert_eq!(bits(last), bits(&chained), "{}", scheme.params().describe());
                let mut local = CurveRefinement::new(&scheme, &pts, &opts).expect("local");
                let mut moved = pts.clone();
                for (i, dy) in [
                    (0, 0.5),
                    (n - 1, -1.5),
                    (1, 2.0),
                    (n / 2, 0.25),
                    (n - 2, 1.0),
                ] {
                    moved[i][1] += dy;
                    local.move_point(i, moved[i]).expect("move");
                }
                let full = refine_curve_levels(&scheme, &moved, &opts).expect("levels");
                for (a, b) in local.levels().iter().zip(&full) {
                    assert_eq!(bits(a), bits(b), "{}", scheme.params().describe());
                }
            }
        }
    }

    #[test]
    fn robust_interpolating_ends_keep_the_end_points() {
        let p = SchemeParams::default()
            .with_nu(2)
            .with_degree(2)
            .with_robust(Robust::Bisquare)
            .with_ends(Ends::Interpolate);
        let s = Scheme::new(p).expect("scheme");
        let pts: Vec<[f64; 2]> = (0..12)
            .map(|i| [i as f64, if i == 5 { 9.0 } else { 0.1 * i as f64 }])
            .collect();
        let out = refine_curve(&s, &pts, &RefineOptions::default().with_levels(3)).expect("refine");
        assert_eq!(
            bits(&[out[0], out[out.len() - 1]]),
            bits(&[pts[0], pts[11]])
        );
    }

    /// The cosine weight of ν = 1 reaches past its first zero in the end windows (the node at
    /// distance 1.75 of an interpolating end fit weighs cos 1.75 < 0): the end rules say so;
    /// uniform and inverse-distance weights, positive everywhere, warn of nothing.
    #[test]
    fn end_rules_with_negative_weights_are_warned_of() {
        let cosine = |ends| {
            Scheme::new(
                SchemeParams::default()
                    .with_nu(1)
                    .with_weight(Weight::Cosine)
                    .with_ends(ends),
            )
            .expect("scheme")
        };
        let w = end_warnings(&cosine(Ends::Interpolate), 0, 1).expect("warnings");
        assert!(
            w.iter()
                .any(|w| matches!(w, Warning::NegativeEndWeights { level: 0, .. })),
            "{w:?}"
        );
        assert!(w.iter().all(|w| w.to_string().contains("end rules")));
        for ends in Ends::ALL {
            for weight in [Weight::Uniform, Weight::Inverse { power: 1.0 }] {
                let s = Scheme::new(
                    SchemeParams::default()
                        .with_nu(2)
                        .with_weight(weight)
                        .with_ends(ends),
                )
                .expect("scheme");
                assert_eq!(end_warnings(&s, 0, 3).expect("warnings"), vec![], "{ends}");
            }
        }
    }
}
