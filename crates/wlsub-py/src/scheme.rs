//! `wlsub.Scheme`: a curve scheme made from the command line's options, its rules, exact rules,
//! mask and analysis.

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wlsub_core::exact;
use wlsub_core::scheme_analysis::analyze_scheme;
use wlsub_core::{Basis, Ends, Robust, Scheme, SchemeOptions, WindowKind};

use crate::convert::{fraction, json_to_py, owned_array, value_error, whole};

/// A WLS subdivision scheme for curves (and, through ``refine_net``, control nets).
///
/// Each rule fits a polynomial of degree ``degree`` (or another basis) by weighted least
/// squares to ``2*nu + 1`` (``window="odd"``) or ``2*nu`` (``window="even"``) consecutive
/// control points and evaluates it at ``arity`` new points. The options are the command
/// line's: ``weight`` is ``uniform``, ``inverse:POWER``, ``exponential:SCALE``,
/// ``gaussian:SIGMA``, ``tricube:H`` or ``cosine``; ``basis`` is ``poly``, ``trig:OMEGA``,
/// ``trig:auto`` or ``hyperbolic:OMEGA``; ``robust`` is ``none``, ``bisquare`` or ``l1``.
///
/// Raises ``ValueError`` (with the command line's message) if the options make no scheme,
/// e.g. ``Scheme(nu=1, degree=5)``.
#[pyclass(name = "Scheme", module = "wlsub", frozen)]
pub struct PyScheme {
    /// Shared with the refinements it runs (which may outlive an interrupted call).
    pub(crate) scheme: std::sync::Arc<Scheme>,
}

/// An exact rule for Python: `(Fraction offset, [Fraction weights] or None)`.
type ExactRule<'py> = (Bound<'py, PyAny>, Option<Vec<Bound<'py, PyAny>>>);

#[pymethods]
impl PyScheme {
    #[new]
    #[pyo3(signature = (weight = "uniform", nu = 1, arity = 2, degree = None, window = "odd", basis = "poly", robust = "none", robust_levels = 1, ends = "extrapolate"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        weight: &str,
        nu: i64,
        arity: i64,
        degree: Option<i64>,
        window: &str,
        basis: &str,
        robust: &str,
        robust_levels: i64,
        ends: &str,
    ) -> PyResult<Self> {
        let robust_levels: u32 = whole("robust_levels", robust_levels)?;
        if robust_levels != 1 && robust == "none" {
            return Err(value_error(format!(
                "robust_levels = {robust_levels} applies to robust schemes: give robust='bisquare' \
                 or 'l1', or leave robust_levels at 1"
            )));
        }
        // A negative ν, b or p is told the range, as the command line tells it (and as 0 or
        // too large a value are told by the checks of the parameters).
        let ranged = |value: i64, what: &str, low: usize, high: usize| -> PyResult<()> {
            if value < 0 {
                return Err(value_error(format!(
                    "{what} must be between {low} and {high}, got {value}"
                )));
            }
            Ok(())
        };
        ranged(nu, "ν", 1, wlsub_core::window::MAX_NU)?;
        ranged(arity, "the arity b", 2, wlsub_core::window::MAX_ARITY)?;
        if let Some(p) = degree {
            ranged(p, "the degree", 0, wlsub_core::basis::MAX_DEGREE)?;
        }
        let options = SchemeOptions {
            weight: weight.to_owned(),
            nu: whole::<usize>("nu", nu)?,
            arity: whole::<usize>("arity", arity)?,
            degree: degree.map(|p| whole("degree", p)).transpose()?,
            window: window.to_owned(),
            basis: basis.to_owned(),
            robust: robust.to_owned(),
            robust_levels,
            ends: ends.to_owned(),
        };
        let params = options.params().map_err(value_error)?;
        let scheme = Scheme::new(params).map_err(value_error)?;
        Ok(PyScheme {
            scheme: std::sync::Arc::new(scheme),
        })
    }

    /// The weight, e.g. ``"inverse:1"``.
    #[getter]
    fn weight(&self) -> String {
        self.scheme.params().weight.to_string()
    }

    /// The half width ν.
    #[getter]
    fn nu(&self) -> usize {
        self.scheme.params().nu
    }

    /// The arity ``b``: new points per coarse point.
    #[getter]
    fn arity(&self) -> usize {
        self.scheme.params().arity
    }

    /// The polynomial degree, or ``None`` for the trigonometric and hyperbolic bases.
    #[getter]
    fn degree(&self) -> Option<usize> {
        self.scheme.params().basis.degree()
    }

    /// ``"odd"`` (``2ν+1`` points) or ``"even"`` (``2ν`` points).
    #[getter]
    fn window(&self) -> &'static str {
        match self.scheme.params().window {
            WindowKind::Odd => "odd",
            WindowKind::Even => "even",
        }
    }

    /// The fitting space, e.g. ``"poly:1"``, ``"trig:auto"``.
    #[getter]
    fn basis(&self) -> String {
        self.scheme.params().basis.to_string()
    }

    /// ``"none"``, ``"bisquare"`` or ``"l1"``.
    #[getter]
    fn robust(&self) -> String {
        self.scheme.params().robust.to_string()
    }

    /// How many levels, from the first, use the robust fit.
    #[getter]
    fn robust_levels(&self) -> u32 {
        self.scheme.params().robust_levels
    }

    /// How an open curve ends: ``"extrapolate"``, ``"clamp"`` or ``"interpolate"``.
    #[getter]
    fn ends(&self) -> &'static str {
        self.scheme.params().ends.name()
    }

    /// Whether the rules change with the level (``cosine`` weights, trigonometric bases).
    #[getter]
    fn non_stationary(&self) -> bool {
        self.scheme.params().is_non_stationary()
    }

    /// The window's nodes λ, ascending: ``[-1, 0, 1]`` for ν = 1, odd.
    #[getter]
    fn nodes(&self) -> Vec<i64> {
        self.scheme.window().nodes()
    }

    /// ``rules(level=0)`` -> list of ``(offset, weights)``, one per new point, ascending offsets.
    ///
    /// ``weights[l]`` multiplies the control point at node ``nodes[l]``; ``offset`` is the
    /// evaluation point relative to node 0.
    #[pyo3(signature = (level = 0))]
    fn rules<'py>(
        &self,
        py: Python<'py>,
        level: i64,
    ) -> PyResult<Vec<(f64, Bound<'py, PyArrayDyn<f64>>)>> {
        let rules = self
            .scheme
            .rules(whole("level", level)?)
            .map_err(value_error)?;
        rules
            .rules
            .iter()
            .map(|r| {
                Ok((
                    r.offset,
                    owned_array(py, &[r.weights.len()], r.weights.clone())?,
                ))
            })
            .collect()
    }

    /// ``exact_rules(level=0)`` -> list of ``(offset, weights)`` in ``fractions.Fraction``.
    ///
    /// ``weights`` is a list of ``Fraction`` where the rule is rational (polynomial bases with
    /// uniform or integer-power inverse-distance weights) and its fractions small enough to
    /// compute exactly (at most 2048 bits a number and 200 000 multiply-adds a system: a wide
    /// window of a high degree, such as a surface of ν = 8 and degree 16, passes them; the
    /// curve rules of ``uniform`` and ``inverse:1`` weights stay within them up to ν = 32 and
    /// degree 3, while higher powers pass them sooner, ``inverse:16`` already at ν = 8), else
    /// ``None``, and ``warnings()`` says "exact fractions were skipped"; ``rules()`` has the
    /// floating-point weights in every case.
    #[pyo3(signature = (level = 0))]
    fn exact_rules<'py>(&self, py: Python<'py>, level: i64) -> PyResult<Vec<ExactRule<'py>>> {
        let rules = self
            .scheme
            .rules(whole("level", level)?)
            .map_err(value_error)?;
        let window = self.scheme.window();
        rules
            .rules
            .iter()
            .enumerate()
            .map(|(alpha, r)| {
                let (num, den) = window.offset_fraction(rules.arity, alpha);
                let offset = fraction(py, &exact::ratio(num, den))?;
                let weights = match &r.exact {
                    Some(e) => Some(
                        e.iter()
                            .map(|q| fraction(py, q))
                            .collect::<PyResult<Vec<_>>>()?,
                    ),
                    None => None,
                };
                Ok((offset, weights))
            })
            .collect()
    }

    /// ``mask(level=0)`` -> the b-ary mask ``a_j`` as an array, ``j = mask_start(level), …``.
    ///
    /// ``a_{α - bλ}`` is the weight of node λ in rule α; the new point ``b i + α`` is
    /// ``Σ_j a_{b i + α - b j} f_j``.
    #[pyo3(signature = (level = 0))]
    fn mask<'py>(&self, py: Python<'py>, level: i64) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let rules = self
            .scheme
            .rules(whole("level", level)?)
            .map_err(value_error)?;
        let coeffs = rules.mask.coeffs.clone();
        owned_array(py, &[coeffs.len()], coeffs)
    }

    /// ``mask_start(level=0)`` -> the index ``j`` of ``mask(level)[0]``.
    #[pyo3(signature = (level = 0))]
    fn mask_start(&self, level: i64) -> PyResult<i64> {
        Ok(self
            .scheme
            .rules(whole("level", level)?)
            .map_err(value_error)?
            .mask
            .start)
    }

    /// ``warnings(level=0)`` -> what a user should know about the rules (negative weights, …).
    #[pyo3(signature = (level = 0))]
    fn warnings(&self, level: i64) -> PyResult<Vec<String>> {
        let rules = self
            .scheme
            .rules(whole("level", level)?)
            .map_err(value_error)?;
        Ok(rules.warnings.iter().map(|w| w.to_string()).collect())
    }

    /// ``analyze(level=None)`` -> dict with the keys of ``wlsub analyze --json``.
    ///
    /// ``sum_rules``, ``generation_degree``, ``reproduction_degree``, ``parameter_shift``,
    /// ``continuity`` (k of C^k, or None), ``holder`` ([lower, upper] Hölder exponent),
    /// ``support``, ``variance_factors``, ``symbol``, ``mask``, ``exact_degrees`` (True where the
    /// sum rules and reproduction were decided in exact fractions), ``warnings`` (what floating
    /// point could not decide: the counts are then lower bounds), ... and, for non-stationary
    /// schemes (analysed at their stationary limit unless ``level`` is given),
    /// ``level_distances`` and ``asymptotically_similar``. ``budget_exhausted`` is True where
    /// the analysis ran past its 10-second safety limit: the bounds are then valid but looser
    /// (the work is capped well below it, so this happens on a machine that is far too busy
    /// only). Runs without the GIL.
    #[pyo3(signature = (level = None))]
    fn analyze<'py>(&self, py: Python<'py>, level: Option<i64>) -> PyResult<Bound<'py, PyDict>> {
        let level = level.map(|k| whole("level", k)).transpose()?;
        let params = self.scheme.params();
        let json = py
            .detach(|| analyze_scheme(params, level).map(|a| a.to_json(params)))
            .map_err(value_error)?;
        Ok(json_to_py(py, &json)?.cast_into::<PyDict>()?)
    }

    /// A one-line description: ``"inverse:1, odd window, ν = 2, b = 2, degree 1"``.
    fn describe(&self) -> String {
        self.scheme.params().describe()
    }

    /// The arguments that make this scheme again (for ``pickle``, ``copy`` and process pools).
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<((), Bound<'py, PyDict>)> {
        let p = self.scheme.params();
        let kwargs = PyDict::new(py);
        kwargs.set_item("weight", p.weight.to_string())?;
        kwargs.set_item("nu", p.nu)?;
        kwargs.set_item("arity", p.arity)?;
        match p.basis {
            Basis::Polynomial { degree } => {
                kwargs.set_item("degree", degree)?;
                kwargs.set_item("basis", "poly")?;
            }
            b => kwargs.set_item("basis", b.to_string())?,
        }
        kwargs.set_item("window", self.window())?;
        kwargs.set_item("robust", p.robust.to_string())?;
        kwargs.set_item("robust_levels", p.robust_levels)?;
        kwargs.set_item("ends", p.ends.to_string())?;
        Ok(((), kwargs))
    }

    /// Schemes of the same parameters are equal (and hash alike).
    fn __eq__(&self, other: PyRef<'_, PyScheme>) -> bool {
        self.scheme.params() == other.scheme.params()
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.__repr__().hash(&mut h);
        h.finish()
    }

    fn __repr__(&self) -> String {
        let p = self.scheme.params();
        let basis = match p.basis {
            Basis::Polynomial { degree } => format!("degree={degree}"),
            b => format!("basis='{b}'"),
        };
        let robust = match p.robust {
            Robust::None => String::new(),
            r => format!(", robust='{r}', robust_levels={}", p.robust_levels),
        };
        let ends = match p.ends {
            Ends::Extrapolate => String::new(),
            e => format!(", ends='{e}'"),
        };
        format!(
            "Scheme(weight='{}', nu={}, arity={}, {basis}, window='{}'{robust}{ends})",
            p.weight,
            p.nu,
            p.arity,
            self.window()
        )
    }
}
