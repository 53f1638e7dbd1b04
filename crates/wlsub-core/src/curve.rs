//! Refinement of curves: polygons of points in the plane (`D = 2`) or in space (`D = 3`).
//!
//! **Closed curves.** New point `b i + α` is rule `α` applied to the window of coarse point `i`,
//! indices taken cyclically: `N` points become `b N`.
//!
//! **Open curves** cover their data and do not shrink. The coarse points sit at parameters
//! `0, …, N-1`; the new points are the scheme's own new points whose parameters lie in
//! `[-1/2, N - 1/2]` (for odd windows and for even windows with even `b` that is `b N` points,
//! for even windows with odd `b` it is `b N + 1`, the points at `±1/2` included, so that the
//! curve reaches `1/(2(b-1))` further at each end in the limit: see [`crate::ends`]). Where the window of a new point would run past
//! an end, the window is shifted inward to the nearest full window of the data, and its fit is
//! evaluated at the same parameter: a one-sided least squares fit, which least squares makes
//! natural. Inside, the points are exactly those of the closed scheme.

use crate::DEFAULT_MAX_POINTS;
use crate::basis::Basis;
use crate::ends::EndState;
use crate::error::SchemeError;
use crate::layout::open_layout_points;
use crate::robust::Robust;
use crate::scheme::{Scheme, SchemeParams};
use crate::sweep::{CHAIN_CHUNK, CurvePlan, Split, run_chain};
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

/// The number of points after `levels` steps from `n`, exact up to `u128::MAX`, which stands
/// for any count past it.
pub fn refined_len(window: Window, arity: usize, n: usize, closed: bool, levels: u32) -> u128 {
    // Past 128 steps of at least ×2 a count above 0 is past `u128::MAX`.
    const STEPS: u32 = 130;
    let mut len = n as u128;
    for _ in 0..levels.min(STEPS) {
        len = len.saturating_mul(arity as u128);
        if !closed && window.kind == WindowKind::Even && arity % 2 == 1 {
            len = len.saturating_add(1);
        }
    }
    if levels > STEPS && len > 0 {
        len = u128::MAX;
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
    let state = EndState::start(scheme.params().ends);
    let (plan, _) = CurvePlan::with_ends(scheme, level, points.len(), closed, robust, state)?;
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
    let plans = curve_plans(scheme, points.len(), opts)?;
    let lens: Vec<usize> = plans.iter().map(CurvePlan::out_len).collect();
    let mut levels = vec![points.to_vec()];
    for (plan, mut out) in plans.iter().zip(level_buffers(&lens)?) {
        let src = &levels[levels.len() - 1];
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
    check_points(total, opts)
}

/// The most points any refinement can make: their bytes (3D points, 24 bytes each) must fit
/// in `isize::MAX`, the largest allocation there is.
pub const ADDRESSABLE_POINTS: u64 = (isize::MAX as u64) / 24;

/// Checks a point count against the cap and against [`ADDRESSABLE_POINTS`].
pub(crate) fn check_points(total: u128, opts: &RefineOptions) -> Result<(), SchemeError> {
    // Steps run at levels `k0, …, k0 + levels − 1`, which must be levels there are.
    if opts.levels > 0 && opts.start_level.checked_add(opts.levels - 1).is_none() {
        return Err(SchemeError::InvalidInput(format!(
            "{} levels from level {} run past the last level, {}",
            opts.levels,
            opts.start_level,
            u32::MAX
        )));
    }
    if total > opts.max_points as u128 {
        return Err(SchemeError::OutputTooLarge {
            levels: opts.levels,
            points: total,
            limit: opts.max_points,
        });
    }
    // Within the user's limit, but past what any allocation holds.
    if total > ADDRESSABLE_POINTS as u128 {
        return Err(SchemeError::OutOfMemory {
            bytes: total.saturating_mul(24),
        });
    }
    Ok(())
}

/// Refuses refined points with a non-finite coordinate: the arithmetic overflowed at the
/// data's scale. Names the first such point (from 1) and the data's largest coordinate.
pub fn check_finite_refinement<const D: usize, const E: usize>(
    refined: &[[f64; D]],
    input: &[[f64; E]],
) -> Result<(), SchemeError> {
    match crate::output::first_non_finite(refined) {
        Some(i) => Err(overflow_error(i, input)),
        None => Ok(()),
    }
}

/// The error of refined point `index` (from 0) not being finite, refined from `input`.
pub fn overflow_error<const E: usize>(index: usize, input: &[[f64; E]]) -> SchemeError {
    let largest = input.iter().flatten().fold(0.0f64, |m, c| m.max(c.abs()));
    SchemeError::InvalidInput(format!(
        "the refinement overflows: refined point {} is not finite, because the data's scale \
         (coordinates up to {largest:e}) is too large for f64 arithmetic; scale the data down",
        index + 1
    ))
}

/// The plans of the `opts.levels` steps from `n` points.
pub(crate) fn curve_plans(
    scheme: &Scheme,
    n: usize,
    opts: &RefineOptions,
) -> Result<Vec<CurvePlan>, SchemeError> {
    let mut plans = Vec::with_capacity(opts.levels as usize);
    let mut n = n;
    let mut state = EndState::start(scheme.params().ends);
    for step in 0..opts.levels {
        let robust = robust_mode(scheme.params(), step);
        let level = opts.start_level + step;
        let (plan, next) = CurvePlan::with_ends(scheme, level, n, opts.closed, robust, state)?;
        n = plan.out_len();
        state = next;
        plans.push(plan);
    }
    Ok(plans)
}

/// Empty buffers with room for `lens[k]` values each, all reserved before any is filled (the
/// largest first), so that a refinement that cannot fit fails before it starts.
pub(crate) fn level_buffers<T>(lens: &[usize]) -> Result<Vec<Vec<T>>, SchemeError> {
    let mut bufs = Vec::with_capacity(lens.len());
    for &len in lens.iter().rev() {
        bufs.push(buffer(len)?);
    }
    bufs.reverse();
    Ok(bufs)
}

/// An empty buffer with room for `len` values, or [`SchemeError::OutOfMemory`] where the
/// allocator cannot give it (instead of an abort).
pub(crate) fn buffer<T>(len: usize) -> Result<Vec<T>, SchemeError> {
    let mut v = Vec::new();
    v.try_reserve_exact(len)
        .map_err(|_| SchemeError::OutOfMemory {
            bytes: (len as u128).saturating_mul(std::mem::size_of::<T>() as u128),
        })?;
    Ok(v)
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
    let plans = curve_plans(scheme, points.len(), opts)?;
    let n = plans.last().map_or(points.len(), CurvePlan::out_len);
    let robust_steps = plans.iter().take_while(|p| p.is_robust()).count();
    let mut current: Option<Vec<[f64; D]>> = None;
    for plan in &plans[..robust_steps] {
        let src = current.as_deref().unwrap_or(points);
        let mut next = buffer(plan.out_len())?;
        plan.run(src, &mut next, split)?;
        current = Some(next);
    }
    let linear = &plans[robust_steps..];
    if linear.is_empty() {
        return Ok(current.unwrap_or_else(|| points.to_vec()));
    }
    let mut out = buffer(n)?;
    run_chain(
        linear,
        current.as_deref().unwrap_or(points),
        &mut out,
        split,
    );
    Ok(out)
}

/// The parameters (in level-0 units) of the points of an open polygon of `n` points after
/// `levels` steps, matching [`refine_curve`]'s order (none for an empty polygon).
pub fn open_parameters(window: Window, arity: usize, n: usize, levels: u32) -> Vec<f64> {
    let mut params: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut spacing = 1.0;
    for _ in 0..levels {
        let Some(&origin) = params.first() else {
            break;
        };
        let layout = open_layout_points(window, arity, params.len());
        let next: Vec<f64> = layout
            .iter()
            .map(|&(i, alpha)| origin + spacing * (i as f64 + window.offset(arity, alpha)))
            .collect();
        params = next;
        spacing /= arity as f64;
    }
    params
}

/// The points a (linear) curve refinement ([`crate::curve::refine_curve`]) holds at once: the
/// final polygon, plus the buffers of each of `threads` threads computing it (one run of final
/// points and the coarser points it needs at every level; see [`CHAIN_CHUNK`]). Robust levels,
/// which are computed one at a time, are not included.
pub fn curve_buffer_points(
    window: Window,
    arity: usize,
    n: usize,
    closed: bool,
    levels: u32,
    threads: usize,
) -> u128 {
    let last = refined_len(window, arity, n, closed, levels);
    let m = window.len() as u128;
    let mut per_thread = 0u128;
    if levels > 0 {
        // The run of final points, and at level L - j about CHAIN_CHUNK / b^j + 2 m points.
        per_thread = CHAIN_CHUNK as u128;
        let mut span = CHAIN_CHUNK as u128;
        for _ in 1..levels {
            span = span / arity as u128 + 2 * m;
            per_thread += span;
        }
        if closed {
            per_thread += span / arity as u128 + 2 * m;
        }
    }
    last.saturating_add(per_thread.saturating_mul(threads as u128))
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
    fn counts_past_64_bits_are_exact_and_past_128_saturate() {
        let odd = Window::new(WindowKind::Odd, 1).expect("window");
        // 9 · 16^20 = 9 · 2^80 and 7 · 2^100, far past u64 and still exact.
        assert_eq!(refined_len(odd, 16, 9, true, 20), 9u128 << 80);
        assert_eq!(refined_len(odd, 2, 7, true, 100), 7u128 << 100);
        assert_eq!(refined_len(odd, 2, 7, true, 1_000_000), u128::MAX);
        assert_eq!(refined_len(odd, 2, 0, true, u32::MAX), 0);
        let e = check_points(
            refined_len(odd, 16, 9, true, 20),
            &RefineOptions::default()
                .with_levels(20)
                .with_max_points(100),
        )
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
        assert!(
            e.contains("would make 10880332376531662572355584 points"),
            "{e}"
        );
        let e = check_points(
            u128::MAX,
            &RefineOptions::default()
                .with_levels(1000)
                .with_max_points(100),
        )
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
        assert!(e.contains("would make more than 10^38 points"), "{e}");
    }

    #[test]
    fn open_curves_reach_the_documented_parameters_in_the_limit() {
        // A line reproduced by the fit: a refined point's x is its parameter. Even b or odd
        // windows stay in [-1/2, N-1/2]; odd b with an even window reaches e = 1/(2(b-1))
        // further, the sum of half a spacing of every level after the first.
        let pts: Vec<[f64; 2]> = (0..5).map(|i| [i as f64, 2.0 * i as f64 + 1.0]).collect();
        for (kind, arity, reach) in [
            (WindowKind::Even, 2, 0.5),
            (WindowKind::Odd, 3, 0.5),
            (WindowKind::Even, 3, 0.75),
            (WindowKind::Even, 5, 0.625),
        ] {
            let s = Scheme::new(SchemeParams::default().with_window(kind).with_arity(arity))
                .expect("scheme");
            // Within 1e-3 of the limit: 2560, 10 935 and 15 625 points.
            let levels = [0, 0, 10, 7, 0, 5][arity];
            let out = refine_curve(&s, &pts, &RefineOptions::default().with_levels(levels))
                .expect("refine");
            let (first, last) = (out[0][0], out[out.len() - 1][0]);
            let label = format!("{kind:?} b = {arity}");
            assert!(
                first >= -reach - 1e-12 && last <= 4.0 + reach + 1e-12,
                "{label}: {first} {last}"
            );
            assert!(
                first < -reach + 1e-3 && last > 4.0 + reach - 1e-3,
                "{label}: {first} {last}"
            );
        }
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

    /// Every polygon has parameters, as many as its refinement has points where it refines:
    /// an empty or too short one too (an editor whose points were all deleted asks for them).
    #[test]
    fn parameters_of_polygons_of_any_length() {
        for window in [WindowKind::Odd, WindowKind::Even] {
            for arity in [2, 3] {
                let params = SchemeParams {
                    arity,
                    ..SchemeParams::default().with_window(window).with_nu(2)
                };
                let s = Scheme::new(params).expect("scheme");
                for n in 0..9 {
                    let pts: Vec<[f64; 2]> = (0..n).map(|i| [i as f64, 0.0]).collect();
                    for levels in 0..4 {
                        let t = open_parameters(s.window(), arity, n, levels);
                        let opts = RefineOptions::default().with_levels(levels);
                        if let Ok(out) = refine_curve(&s, &pts, &opts) {
                            assert_eq!(t.len(), out.len(), "{window:?} {arity} {n} {levels}");
                        }
                        if n == 0 {
                            assert!(t.is_empty());
                        }
                    }
                }
            }
        }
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

    fn tricube(h: f64) -> Scheme {
        Scheme::new(
            SchemeParams::default()
                .with_weight(Weight::Tricube { h })
                .with_nu(2)
                .with_degree(2),
        )
        .expect("scheme")
    }

    #[test]
    fn an_open_end_out_of_the_weights_reach_says_why() {
        // The first new point sits 1/4 spacing before point 0; within the tricube half width 2
        // lie only points 0 and 1 (at 0.25 and 1.25), and a quadratic needs 3 (point 2 is at
        // 2.25): no window of the data can fit it.
        let pts: Vec<[f64; 2]> = (0..8).map(|i| [i as f64, (i * i) as f64]).collect();
        let opts = RefineOptions::default().with_levels(2);
        let e = refine_curve(&tricube(2.0), &pts, &opts)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        for part in [
            "first new point of the open polygon at level 0",
            "parameter -0.25, 0.25 before the first point",
            "only 2 points have nonzero weight there and the fit needs 3",
            "a tricube half width above 2.25",
        ] {
            assert!(e.contains(part), "{e}");
        }
        assert!(!e.contains('\n'));
        // The live-editing path refuses it alike.
        let local = crate::local::CurveRefinement::new(&tricube(2.0), &pts, &opts).err();
        assert_eq!(local.map(|e| e.to_string()), Some(e));
        // Closed, every window is centred on its point and reaches 4 points.
        assert!(refine_curve(&tricube(2.0), &pts, &opts.with_closed(true)).is_ok());
        // Clamped ends put the first new point on point 0 (b = 3) or a quarter spacing inside
        // (b = 2): the message says so, not "-0 before" or "-0.25 before" it.
        for (arity, nu, place) in [
            (3, 2, "(parameter 0, at the first point)"),
            (2, 3, "(parameter 0.25, 0.25 after the first point)"),
        ] {
            let mut p = SchemeParams::default()
                .with_weight(Weight::Tricube { h: 3.0 })
                .with_nu(nu)
                .with_arity(arity)
                .with_degree(4);
            p.ends = crate::Ends::Clamp;
            let quartic: Vec<[f64; 2]> = (0..8).map(|i| [i as f64, (i as f64).powi(4)]).collect();
            let e = refine_curve(&Scheme::new(p).expect("scheme"), &quartic, &opts)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains(place), "{e}");
        }
    }

    #[test]
    fn a_weight_reaching_the_third_point_fits_the_open_end() {
        // Half width 2.3 > 2.25: three points in reach; a degree-2 fit reproduces a parabola,
        // also extrapolated by the shifted end windows.
        let scheme = tricube(2.3);
        let f = |t: f64| 0.5 * t * t - 2.0 * t + 1.0;
        let pts: Vec<[f64; 2]> = (0..8).map(|i| [i as f64, f(i as f64)]).collect();
        let opts = RefineOptions::default().with_levels(2);
        let out = refine_curve(&scheme, &pts, &opts).expect("refine");
        let params = open_parameters(scheme.window(), 2, 8, 2);
        assert_eq!(out.len(), params.len());
        for (p, t) in out.iter().zip(&params) {
            assert!(
                (p[0] - t).abs() < 1e-11 && (p[1] - f(*t)).abs() < 1e-10,
                "{p:?} {t}"
            );
        }
        // Moves of the end points give the full refinement's bits.
        let mut r = crate::local::CurveRefinement::new(&scheme, &pts, &opts).expect("local");
        let mut moved = pts.clone();
        for (i, p) in [(0, [0.5, 3.0]), (7, [7.5, -1.0])] {
            r.move_point(i, p).expect("move");
            moved[i] = p;
        }
        let full = refine_curve_levels(&scheme, &moved, &opts).expect("refine");
        for (a, b) in r.levels().iter().zip(&full) {
            let bits = |v: &[[f64; 2]]| v.iter().map(|p| p.map(f64::to_bits)).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b));
        }
    }
}
