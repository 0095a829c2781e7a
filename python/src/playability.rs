//! The playability formulas of docs/physics.md §7 over numpy arrays (the Python half broadcasts
//! its arguments to 1-D arrays of one length first): Schelleng's Eqs. 3 and 4, F_min of
//! Eqs. 5 and 11 against the played note (`rosin minforce`), bridge and bowing-point
//! admittances (Eqs. 9, 10, 16, 17) and the Q-factor table (`rosin qfactors`).

use crate::errors::bad;
use crate::options;
use nalgebra::Complex;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rosin::playability::{
    BowPoint, Bowing, DeltaMu, MinForceSolver, SympatheticString, Torsion,
    admittance_with_sympathetic, mode_q_table, schelleng_max_force_n, schelleng_min_force_n,
    wedge_apex_beta,
};

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(schelleng_fmin, m)?)?;
    m.add_function(wrap_pyfunction!(schelleng_fmax, m)?)?;
    m.add_function(wrap_pyfunction!(wedge_apex, m)?)?;
    m.add_function(wrap_pyfunction!(minforce, m)?)?;
    m.add_function(wrap_pyfunction!(bridge_admittance, m)?)?;
    m.add_function(wrap_pyfunction!(bow_admittance, m)?)?;
    m.add_function(wrap_pyfunction!(qfactors, m)?)?;
    m.add_function(wrap_pyfunction!(string_params, m)?)?;
    Ok(())
}

fn v(a: &PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<Vec<f64>> {
    Ok(a.as_slice()
        .map_err(|_| bad(format!("{what}: a contiguous float64 array")))?
        .to_vec())
}

fn same_len(lens: &[usize]) -> PyResult<usize> {
    let n = lens[0];
    if lens.iter().all(|&l| l == n) {
        Ok(n)
    } else {
        Err(bad(
            "the arrays must have one length (broadcast them first)",
        ))
    }
}

/// `f` of the arrays `args` (each named for its error), element by element: they must be
/// contiguous and of one length.
fn elementwise<'py, const N: usize>(
    py: Python<'py>,
    args: [(&PyReadonlyArray1<'py, f64>, &str); N],
    f: impl Fn([f64; N]) -> f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let cols = args
        .iter()
        .map(|&(a, what)| v(a, what))
        .collect::<PyResult<Vec<_>>>()?;
    let n = same_len(&cols.iter().map(Vec::len).collect::<Vec<_>>())?;
    Ok(PyArray1::from_vec(
        py,
        (0..n)
            .map(|i| f(std::array::from_fn(|k| cols[k][i])))
            .collect(),
    ))
}

/// Schelleng's minimum bow force, Eq. 3, N, element by element (torsion ignored).
#[pyfunction]
fn schelleng_fmin<'py>(
    py: Python<'py>,
    bow_speed_mps: PyReadonlyArray1<'py, f64>,
    z0_kg_s: PyReadonlyArray1<'py, f64>,
    r_kg_s: PyReadonlyArray1<'py, f64>,
    beta: PyReadonlyArray1<'py, f64>,
    dmu: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    elementwise(
        py,
        [
            (&bow_speed_mps, "bow_speed_mps"),
            (&z0_kg_s, "z0_kg_s"),
            (&r_kg_s, "r_kg_s"),
            (&beta, "beta"),
            (&dmu, "dmu"),
        ],
        |[a, b, c, d, e]| schelleng_min_force_n(a, b, c, d, e, Torsion::Ignored),
    )
}

/// Schelleng's maximum bow force, Eq. 4, N, element by element (torsion ignored).
#[pyfunction]
fn schelleng_fmax<'py>(
    py: Python<'py>,
    bow_speed_mps: PyReadonlyArray1<'py, f64>,
    z0_kg_s: PyReadonlyArray1<'py, f64>,
    beta: PyReadonlyArray1<'py, f64>,
    dmu: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    elementwise(
        py,
        [
            (&bow_speed_mps, "bow_speed_mps"),
            (&z0_kg_s, "z0_kg_s"),
            (&beta, "beta"),
            (&dmu, "dmu"),
        ],
        |[a, b, d, e]| schelleng_max_force_n(a, b, d, e, Torsion::Ignored),
    )
}

/// The apex of Schelleng's wedge β = Z_0/(4R), element by element.
#[pyfunction]
fn wedge_apex<'py>(
    py: Python<'py>,
    z0_kg_s: PyReadonlyArray1<'py, f64>,
    r_kg_s: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    elementwise(
        py,
        [(&z0_kg_s, "z0_kg_s"), (&r_kg_s, "r_kg_s")],
        |[a, b]| wedge_apex_beta(a, b),
    )
}

fn check_beta(beta: f64) -> PyResult<()> {
    if beta > 0.0 && beta < 0.5 {
        Ok(())
    } else {
        Err(bad(format!("beta {beta}: must be in (0, 0.5)")))
    }
}

/// F_min of Eqs. 5 and 11 and F_max of Eq. 4 at each played note `f0_hz` (`rosin
/// minforce`): columns f0_hz, fmin_eq5_n, fmin_eq11_n, fmax_n, brace_eq5_s_kg,
/// brace_eq11_s_kg.
#[pyfunction]
#[pyo3(signature = (f0_hz, *, strings="cello", string="C", body=None, beta=1.0/9.21,
    bow_speed_mps=0.05, dmu=0.5, sympathetic=Vec::new()))]
#[allow(clippy::too_many_arguments)]
fn minforce<'py>(
    py: Python<'py>,
    f0_hz: PyReadonlyArray1<'py, f64>,
    strings: &str,
    string: &str,
    body: Option<&Bound<'py, PyAny>>,
    beta: f64,
    bow_speed_mps: f64,
    dmu: f64,
    sympathetic: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let f0 = v(&f0_hz, "f0_hz")?;
    let bowed = options::string(strings, string)?;
    let (_, modes) = body_or(py, body, "wolf")?;
    check_beta(beta)?;
    if !(bow_speed_mps.is_finite() && bow_speed_mps > 0.0) {
        return Err(bad("bow_speed_mps: must be a positive speed"));
    }
    if !(dmu.is_finite() && dmu > 0.0) {
        return Err(bad("dmu: Δμ must be positive"));
    }
    if let Some(x) = f0.iter().find(|&&f| !(f.is_finite() && f > 0.0)) {
        return Err(bad(format!("f0_hz: {x} is not a positive frequency")));
    }
    let mut open = Vec::new();
    for name in &sympathetic {
        let s = options::string(strings, name)?;
        if std::ptr::eq(s, bowed) {
            return Err(bad(format!(
                "sympathetic `{name}` is the bowed string; it cannot also ring open"
            )));
        }
        open.push(SympatheticString::open(s));
    }
    let bowing = Bowing {
        bow_speed_mps,
        beta,
        z0_kg_s: bowed.z0_kg_s(),
        delta_mu: DeltaMu::Constant(dmu),
        torsion: Torsion::Ignored,
    };
    let points = py.detach(|| {
        let mut solver = MinForceSolver::default();
        let y = |f: f64| admittance_with_sympathetic(&modes, &open, f);
        f0.iter()
            .map(|&f| solver.point(&bowing, f, y))
            .collect::<Vec<_>>()
    });
    let d = PyDict::new(py);
    let col = |f: fn(&rosin::playability::MinForcePoint) -> f64| {
        PyArray1::from_vec(py, points.iter().map(f).collect())
    };
    d.set_item("f0_hz", col(|p| p.f0_hz))?;
    d.set_item("fmin_eq5_n", col(|p| p.min_force_eq5_n))?;
    d.set_item("fmin_eq11_n", col(|p| p.min_force_eq11_n))?;
    d.set_item("fmax_n", col(|p| p.max_force_n))?;
    d.set_item("brace_eq5_s_kg", col(|p| p.brace_eq5_s_kg))?;
    d.set_item("brace_eq11_s_kg", col(|p| p.brace_eq11_s_kg))?;
    Ok(d)
}

fn body_or(
    py: Python<'_>,
    body: Option<&Bound<'_, PyAny>>,
    default: &str,
) -> PyResult<(String, Vec<rosin::body::Mode>)> {
    match body {
        Some(b) => options::body(b),
        None => options::body(&pyo3::types::PyString::new(py, default).into_any()),
    }
}

/// The bridge admittance Y(f) of `body` (Eq. 12), s/kg, complex, e^{+iωt}; with
/// `sympathetic` open strings of `strings` on the bridge (Eq. 17).
#[pyfunction]
#[pyo3(signature = (freq_hz, *, body=None, strings="cello", sympathetic=Vec::new()))]
fn bridge_admittance<'py>(
    py: Python<'py>,
    freq_hz: PyReadonlyArray1<'py, f64>,
    body: Option<&Bound<'py, PyAny>>,
    strings: &str,
    sympathetic: Vec<String>,
) -> PyResult<Bound<'py, PyArray1<Complex<f64>>>> {
    let f = v(&freq_hz, "freq_hz")?;
    let (_, modes) = body_or(py, body, "cello")?;
    let open = sympathetic
        .iter()
        .map(|n| options::string(strings, n).map(SympatheticString::open))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(PyArray1::from_vec(
        py,
        f.iter()
            .map(|&x| admittance_with_sympathetic(&modes, &open, x))
            .collect(),
    ))
}

/// The bowing-point admittances of `string` stopped to sound `stop_at_hz` (default open)
/// bowed at `beta` on `body`: columns y_bridge (Eq. 12), y_tb (Eq. 9), y_t (Eq. 10),
/// y_r (Eq. 16, lossless torsion), complex, s/kg.
#[pyfunction]
#[pyo3(signature = (freq_hz, *, strings="cello", string="D", body=None, beta=0.1,
    stop_at_hz=None))]
fn bow_admittance<'py>(
    py: Python<'py>,
    freq_hz: PyReadonlyArray1<'py, f64>,
    strings: &str,
    string: &str,
    body: Option<&Bound<'py, PyAny>>,
    beta: f64,
    stop_at_hz: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let f = v(&freq_hz, "freq_hz")?;
    let s = options::string(strings, string)?;
    let (_, modes) = body_or(py, body, "cello")?;
    check_beta(beta)?;
    let play = stop_at_hz.unwrap_or(s.open_freq_hz);
    options::check_pitch(s, play, "stop_at_hz")?;
    let bp = BowPoint::new(s, s.stopped_length_m(play), beta);
    let y: Vec<Complex<f64>> = f
        .iter()
        .map(|&x| rosin::body::admittance(&modes, x))
        .collect();
    let d = PyDict::new(py);
    let col = |g: &dyn Fn(f64, Complex<f64>) -> Complex<f64>| {
        PyArray1::from_vec(py, f.iter().zip(&y).map(|(&x, &y)| g(x, y)).collect())
    };
    d.set_item("y_bridge", col(&|_, y| y))?;
    d.set_item("y_tb", col(&|x, y| bp.bridge_side(x, y)))?;
    d.set_item("y_t", col(&|x, y| bp.transverse(x, y)))?;
    d.set_item("y_r", col(&|x, _| bp.torsional(x)))?;
    Ok(d)
}

/// The Q-factors of modes 1..=`num_modes` of `string` (`rosin qfactors`): columns n,
/// freq_hz, q_rigid, q_with_body, q_body, q_finger_stopped_rigid,
/// q_finger_stopped_with_body, eta_body.
#[pyfunction]
#[pyo3(signature = (*, strings="cello", string="D", body=None, num_modes=15, stop_at_hz=None))]
fn qfactors<'py>(
    py: Python<'py>,
    strings: &str,
    string: &str,
    body: Option<&Bound<'py, PyAny>>,
    num_modes: usize,
    stop_at_hz: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = options::string(strings, string)?;
    let (_, modes) = body_or(py, body, "cello")?;
    if !(1..=1000).contains(&num_modes) {
        return Err(bad("num_modes: must be 1 to 1000"));
    }
    let play = stop_at_hz.unwrap_or(s.open_freq_hz);
    options::check_pitch(s, play, "stop_at_hz")?;
    let table = mode_q_table(s, s.stopped_length_m(play), num_modes, |f| {
        rosin::body::admittance(&modes, f)
    });
    let d = PyDict::new(py);
    let col = |g: fn(&rosin::playability::ModeQ) -> f64| {
        PyArray1::from_vec(py, table.iter().map(g).collect())
    };
    d.set_item(
        "n",
        PyArray1::from_vec(py, table.iter().map(|m| m.n as i64).collect()),
    )?;
    d.set_item("freq_hz", col(|m| m.freq_hz))?;
    d.set_item("q_rigid", col(|m| m.q_rigid))?;
    d.set_item("q_with_body", col(|m| m.q_with_body))?;
    d.set_item("q_body", col(|m| m.q_body_only()))?;
    d.set_item("q_finger_stopped_rigid", col(|m| m.q_finger_stopped_rigid))?;
    d.set_item(
        "q_finger_stopped_with_body",
        col(|m| m.q_finger_stopped_with_body),
    )?;
    d.set_item("eta_body", col(|m| m.eta_body))?;
    Ok(d)
}

/// The physical data of string `string` of `strings`: name, open_freq_hz, z0_kg_s,
/// wave_speed_mps, open_length_m, torsion_impedance_kg_s, torsion_speed_mps.
#[pyfunction]
#[pyo3(signature = (strings="cello", string="D"))]
fn string_params<'py>(
    py: Python<'py>,
    strings: &str,
    string: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let s = options::string(strings, string)?;
    let d = PyDict::new(py);
    d.set_item("name", s.name)?;
    d.set_item("open_freq_hz", s.open_freq_hz)?;
    d.set_item("z0_kg_s", s.z0_kg_s())?;
    d.set_item("wave_speed_mps", s.wave_speed_mps())?;
    d.set_item("open_length_m", s.open_length_m())?;
    d.set_item("torsion_impedance_kg_s", s.torsion_impedance_kg_s)?;
    d.set_item("torsion_speed_mps", s.torsion_speed_mps())?;
    Ok(d)
}
