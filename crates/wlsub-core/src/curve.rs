//! Refinement of curves: polygons of points in the plane (`D = 2`) or in space (`D = 3`).
//!
//! **Closed curves.** New point `b i + α` is rule `α` applied to the window of coarse point `i`,
//! indices taken cyclically: `N` points become `b N`.
//!
//! **Open curves** cover their data and do not shrink. The coarse points sit at parameters
//! `0, …, N-1`; the new points are the scheme's own new points whose parameters lie in
//! `[-1/2, N - 1/2]` (for odd windows and for even windows with even `b` that is `b N` points,
//! for even windows with odd `b` it is `b N + 1`). Where the window of a new point would run past
//! an end, the window is shifted inward to the nearest full window of the data, and its fit is
//! evaluated at the same parameter: a one-sided least squares fit, which least squares makes
//! natural. Inside, the points are exactly those of the closed scheme.

use crate::DEFAULT_MAX_POINTS;
use crate::basis::Basis;
use crate::error::SchemeError;
use crate::robust::Robust;
use crate::scheme::{Scheme, SchemeParams};
use crate::sweep::{CurvePlan, Split, run_chain};
use crate::window::{Window, WindowKind};

/// How to refine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct RefineOptions {
    /// The number of refinement steps `L` (default 4).
    pub levels: u32,
    /// The level `k0` of the first step, for non-stationary schemes (default 0).
    pub start_level: u32,
    /// Closed (cyclic) or open (default open).
    pub closed: bool,
    /// Refuse to make more points than this (default [`DEFAULT_MAX_POINTS`]).
    pub max_points: u64,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            levels: 4,
            start_level: 0,
            closed: false,
            max_points: DEFAULT_MAX_POINTS,
        }
    }
}

impl RefineOptions {
    /// With `levels` steps.
    pub const fn with_levels(mut self, levels: u32) -> Self {
        self.levels = levels;
        self
    }
    /// Starting at level `k0`.
    pub const fn with_start_level(mut self, k0: u32) -> Self {
        self.start_level = k0;
        self
    }
    /// Closed or open.
    pub const fn with_closed(mut self, closed: bool) -> Self {
        self.closed = closed;
        self
    }
    /// With a cap on the output size.
    pub const fn with_max_points(mut self, max_points: u64) -> Self {
        self.max_points = max_points;
        self
    }
}

/// The number of points one refinement step makes from `n`.
pub fn step_len(window: Window, arity: usize, n: usize, closed: bool) -> usize {
    if !closed && window.kind == WindowKind::Even && arity % 2 == 1 {
        arity * n + 1
    } else {
        arity * n
    }
}

/// The number of points after `levels` steps from `n`, saturating.
pub fn refined_len(window: Window, arity: usize, n: usize, closed: bool, levels: u32) -> u128 {
    let mut len = n as u128;
    for _ in 0..levels {
        len = len.saturating_mul(arity as u128);
        if !closed && window.kind == WindowKind::Even && arity % 2 == 1 {
            len = len.saturating_add(1);
        }
        if len > u64::MAX as u128 {
            return len;
        }
    }
    len
}

/// Checks the data: finite coordinates and enough points for the window.
pub fn check_polygon<const D: usize>(
    points: &[[f64; D]],
    window: Window,
    what: &str,
) -> Result<(), SchemeError> {
    if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(SchemeError::InvalidInput(format!(
            "point {} of {what} is not finite",
            i + 1
        )));
    }
    if points.len() < window.len() {
        return Err(SchemeError::TooFewPoints {
            what: what.to_owned(),
            have: points.len(),
            needed: window.len(),
            window: window.to_string(),
        });
    }
    Ok(())
}

/// The coarse indices `i` whose new points an open polygon of `n` points has: `0..=n-1` (odd
/// windows) or `-1..=n-1` (even windows; see [`open_layout_keeps`] for which `α`).
pub(crate) fn open_layout_range(window: Window, n: usize) -> (i64, i64) {
    let n = n as i64;
    match window.kind {
        WindowKind::Odd => (0, n - 1),
        WindowKind::Even => (-1, n - 1),
    }
}

/// Whether an open polygon of `n` points has new point `(i, α)`: even windows keep only the
/// new points of parameter `≥ -1/2` at `i = -1` and `≤ n - 1/2` at `i = n - 1`.
#[inline]
pub(crate) fn open_layout_keeps(
    window: Window,
    arity: usize,
    n: usize,
    i: i64,
    alpha: usize,
) -> bool {
    match window.kind {
        WindowKind::Odd => true,
        WindowKind::Even => {
            let first_alpha = arity.saturating_sub(1).div_ceil(2);
            let last_alpha = (arity - 1) / 2;
            (i != -1 || alpha >= first_alpha) && (i != n as i64 - 1 || alpha <= last_alpha)
        }
    }
}

/// The (coarse index, rule) pairs of the new points of an open polygon of `n` points, in order.
pub(crate) fn open_layout_points(window: Window, arity: usize, n: usize) -> Vec<(i64, usize)> {
    let (lo, hi) = open_layout_range(window, n);
    let mut layout = Vec::new();
    for i in lo..=hi {
        for alpha in 0..arity {
            if open_layout_keeps(window, arity, n, i, alpha) {
                layout.push((i, alpha));
            }
        }
    }
    layout
}

/// One refinement step at level `level`, writing the new polygon into `out` (cleared first).
///
/// The step is a sweep over precomputed rules ([`crate::sweep`]); large polygons use all
/// threads, with the same result.
pub fn refine_step<const D: usize>(
    scheme: &Scheme,
    level: u32,
    points: &[[f64; D]],
    closed: bool,
    robust: Robust,
    out: &mut Vec<[f64; D]>,
) -> Result<(), SchemeError> {
    check_polygon(points, scheme.window(), "the polygon")?;
    let plan = CurvePlan::new(scheme, level, points.len(), closed, robust)?;
    plan.run(points, out, Split::DEFAULT)
}

/// Resolves `trig:auto` for a closed polygon of `n` points starting at level `k0`
/// (`ω = 2π b^{k0} / N`, so that the spacing at level `k0` is one `N`-th of the circle).
pub(crate) fn resolved_scheme(
    scheme: &Scheme,
    n: usize,
    opts: &RefineOptions,
) -> Result<Option<Scheme>, SchemeError> {
    if scheme.params().basis != Basis::TrigAuto {
        return Ok(None);
    }
    if !opts.closed {
        return Err(SchemeError::InvalidParameter(
            "trig:auto needs a closed curve (ω = 2π/N); give trig:OMEGA for an open one".to_owned(),
        ));
    }
    let omega = Basis::auto_omega(n, scheme.arity(), opts.start_level)?;
    scheme.with_resolved_basis(Basis::Trig { omega }).map(Some)
}

/// Refines `points` and returns every level, the input first.
pub fn refine_curve_levels<const D: usize>(
    scheme: &Scheme,
    points: &[[f64; D]],
    opts: &RefineOptions,
) -> Result<Vec<Vec<[f64; D]>>, SchemeError> {
    let resolved = resolved_scheme(scheme, points.len(), opts)?;
    let scheme = resolved.as_ref().unwrap_or(scheme);
    let window = scheme.window();
    check_polygon(points, window, "the polygon")?;
    check_size(window, scheme.arity(), points.len(), opts)?;
    let mut levels = vec![points.to_vec()];
    for step in 0..opts.levels {
        let src = &levels[step as usize];
        let plan = CurvePlan::new(
            scheme,
            opts.start_level + step,
            src.len(),
            opts.closed,
            robust_mode(scheme.params(), step),
        )?;
        let mut out = Vec::with_capacity(plan.out_len());
        plan.run(src, &mut out, Split::DEFAULT)?;
        levels.push(out);
    }
    Ok(levels)
}

pub(crate) fn robust_mode(params: &SchemeParams, step: u32) -> Robust {
    if step < params.robust_levels {
        params.robust
    } else {
        Robust::None
    }
}

/// Checks the output size against the cap before any work is done.
pub fn check_size(
    window: Window,
    arity: usize,
    n: usize,
    opts: &RefineOptions,
) -> Result<(), SchemeError> {
    let total = refined_len(window, arity, n, opts.closed, opts.levels);
    if total > opts.max_points as u128 {
        return Err(SchemeError::OutputTooLarge {
            levels: opts.levels,
            points: total,
            limit: opts.max_points,
        });
    }
    Ok(())
}

/// Refines `points` `opts.levels` times and returns the finest polygon.
///
/// The linear levels run as one pass ([`crate::sweep`]): every run of final points is computed
/// from the coarser points it needs in small buffers, so no intermediate polygon is stored and
/// the memory held is the result plus a few thousand points per thread
/// ([`crate::sweep::curve_buffer_points`]). Robust levels are computed one at a time first.
pub fn refine_curve<const D: usize>(
    scheme: &Scheme,
    points: &[[f64; D]],
    opts: &RefineOptions,
) -> Result<Vec<[f64; D]>, SchemeError> {
    refine_curve_with(scheme, points, opts, Split::DEFAULT)
}

pub(crate) fn refine_curve_with<const D: usize>(
    scheme: &Scheme,
    points: &[[f64; D]],
    opts: &RefineOptions,
    split: Split,
) -> Result<Vec<[f64; D]>, SchemeError> {
    let resolved = resolved_scheme(scheme, points.len(), opts)?;
    let scheme = resolved.as_ref().unwrap_or(scheme);
    let window = scheme.window();
    let b = scheme.arity();
    check_polygon(points, window, "the polygon")?;
    check_size(window, b, points.len(), opts)?;
    let mut plans = Vec::with_capacity(opts.levels as usize);
    let mut n = points.len();
    for step in 0..opts.levels {
        let robust = robust_mode(scheme.params(), step);
        let plan = CurvePlan::new(scheme, opts.start_level + step, n, opts.closed, robust)?;
        n = plan.out_len();
        plans.push(plan);
    }
    let robust_steps = plans.iter().take_while(|p| p.is_robust()).count();
    let mut current: Option<Vec<[f64; D]>> = None;
    for plan in &plans[..robust_steps] {
        let src = current.as_deref().unwrap_or(points);
        let mut next = Vec::with_capacity(plan.out_len());
        plan.run(src, &mut next, split)?;
        current = Some(next);
    }
    let linear = &plans[robust_steps..];
    if linear.is_empty() {
        return Ok(current.unwrap_or_else(|| points.to_vec()));
    }
    let mut out = Vec::with_capacity(n);
    run_chain(
        linear,
        current.as_deref().unwrap_or(points),
        &mut out,
        split,
    );
    Ok(out)
}

/// The parameters (in level-0 units) of the points of an open polygon of `n` points after
/// `levels` steps, matching [`refine_curve`]'s order.
pub fn open_parameters(window: Window, arity: usize, n: usize, levels: u32) -> Vec<f64> {
    let mut params: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut spacing = 1.0;
    for _ in 0..levels {
        let layout = open_layout_points(window, arity, params.len());
        let origin = params[0];
        let next: Vec<f64> = layout
            .iter()
            .map(|&(i, alpha)| origin + spacing * (i as f64 + window.offset(arity, alpha)))
            .collect();
        params = next;
        spacing /= arity as f64;
    }
    params
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::weight::Weight;

    #[test]
    fn open_counts() {
        let odd = Window::new(WindowKind::Odd, 1).expect("window");
        let even = Window::new(WindowKind::Even, 1).expect("window");
        assert_eq!(open_layout_points(odd, 2, 5).len(), 10);
        assert_eq!(open_layout_points(even, 2, 5).len(), 10);
        assert_eq!(open_layout_points(even, 3, 5).len(), 16);
        assert_eq!(refined_len(even, 3, 5, false, 2), 49);
    }

    #[test]
    fn open_line_is_reproduced_and_covers_the_data() {
        // Degree-1 fits reproduce lines, also with shifted windows at the ends.
        let s = Scheme::new(
            SchemeParams::default()
                .with_weight(Weight::Inverse { power: 1.0 })
                .with_nu(2),
        )
        .expect("scheme");
        let pts: Vec<[f64; 2]> = (0..7).map(|i| [i as f64, 2.0 * i as f64 + 1.0]).collect();
        let out = refine_curve(&s, &pts, &RefineOptions::default().with_levels(3)).expect("refine");
        let params = open_parameters(s.window(), 2, 7, 3);
        assert_eq!(out.len(), 56);
        for (p, t) in out.iter().zip(&params) {
            assert!((p[0] - t).abs() < 1e-12 && (p[1] - (2.0 * t + 1.0)).abs() < 1e-12);
        }
        assert!(out[0][0] < 0.0 && out[55][0] > 6.0);
    }

    #[test]
    fn too_short_and_too_large_are_refused() {
        let s = Scheme::new(SchemeParams::default().with_nu(2)).expect("scheme");
        let e = refine_curve(&s, &[[0.0, 0.0]; 4], &RefineOptions::default()).err();
        assert!(matches!(
            e,
            Some(SchemeError::TooFewPoints { needed: 5, .. })
        ));
        let e = refine_curve(
            &s,
            &[[0.0, 0.0]; 10],
            &RefineOptions::default().with_levels(40),
        )
        .err();
        assert!(matches!(e, Some(SchemeError::OutputTooLarge { .. })));
        let e = refine_curve(&s, &[[f64::NAN, 0.0]; 10], &RefineOptions::default()).err();
        assert!(matches!(e, Some(SchemeError::InvalidInput(_))));
    }
}
