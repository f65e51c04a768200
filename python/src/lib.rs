//! The Python module `bike_aim._bike_aim`: the compiled racebike model
//! (`generated::racebike`) behind a `Model` class whose functions take
//! NumPy arrays of one state, shape (12,), or of many, shape (n, 12), and
//! return arrays shaped alike ((11, 11) or (n, 11, 11) for M); the loop
//! over states runs here, in Rust, with the GIL released.

use std::collections::HashMap;

use generated::racebike::{self as rb, N_Y, N_Z, Params};
use numpy::ndarray::ArrayView2;
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

/// The racebike model with its parameters.
#[pyclass(module = "bike_aim", frozen)]
struct Model {
    m: rb::Model,
}

/// A (n, len) view of `a` (shape (len,) or (n, len)), whether it was one
/// state, or a ValueError naming `what`.
fn states<'a>(
    a: &'a PyReadonlyArrayDyn<'_, f64>,
    len: usize,
    what: &str,
) -> PyResult<(ArrayView2<'a, f64>, bool)> {
    let v = a.as_array();
    let shape = a.shape().to_vec();
    let bad = || {
        PyValueError::new_err(format!(
            "`{what}` has shape {shape:?}: expected ({len},) for one state or (n, {len}) for n states"
        ))
    };
    match shape.as_slice() {
        [l] if *l == len => Ok((v.into_shape_with_order((1, len)).map_err(|_| bad())?, true)),
        [_, l] if *l == len => Ok((v.into_dimensionality().map_err(|_| bad())?, false)),
        _ => Err(bad()),
    }
}

/// States y and z given together, as (n, 12) and (n, 11) views, with the
/// same count.
fn paired<'a>(
    y: &'a PyReadonlyArrayDyn<'_, f64>,
    z: &'a PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<(ArrayView2<'a, f64>, ArrayView2<'a, f64>, bool)> {
    let (ys, single) = states(y, N_Y, "y")?;
    let (zs, _) = states(z, N_Z, "z")?;
    if zs.nrows() != ys.nrows() {
        return Err(PyValueError::new_err(format!(
            "`y` holds {} states and `z` {}",
            ys.nrows(),
            zs.nrows()
        )));
    }
    Ok((ys, zs, single))
}

fn row<const N: usize>(v: &ArrayView2<'_, f64>, i: usize) -> [f64; N] {
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(v.row(i).iter()) {
        *o = *x;
    }
    out
}

/// Arrays of per-state results: (n, a...) or, for one state, (a...).
fn shaped<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    n: usize,
    dims: &[usize],
    single: bool,
) -> Bound<'py, PyArrayDyn<f64>> {
    let mut shape = if single { vec![] } else { vec![n] };
    shape.extend_from_slice(dims);
    numpy::ndarray::ArrayD::from_shape_vec(shape, data)
        .expect("sizes agree")
        .into_pyarray(py)
}

#[pymethods]
impl Model {
    /// The racebike with the spec's parameters, or with `params` (a dict of
    /// base parameters in SI units) in their place.
    #[new]
    #[pyo3(signature = (params=None))]
    fn new(params: Option<HashMap<String, f64>>) -> PyResult<Self> {
        let mut values = Params::default().to_array();
        for (name, v) in params.unwrap_or_default() {
            match Params::NAMES.iter().position(|n| *n == name) {
                Some(k) => values[k] = v,
                None if Params::DERIVED_NAMES.contains(&name.as_str()) => {
                    return Err(PyValueError::new_err(format!(
                        "`{name}` is derived in the spec: set the parameters it is computed from"
                    )));
                }
                None => {
                    return Err(PyValueError::new_err(format!(
                        "unknown parameter `{name}` (the base parameters: {})",
                        Params::NAMES.join(", ")
                    )));
                }
            }
        }
        let m = rb::Model::new(Params::from_array(&values))
            .map_err(|e| PyValueError::new_err(e.message))?;
        Ok(Model { m })
    }

    /// Names of the generalized coordinates y (12).
    #[getter]
    fn y_names(&self) -> Vec<&'static str> {
        rb::Y_NAMES.to_vec()
    }

    /// Names of the generalized velocities z (11).
    #[getter]
    fn z_names(&self) -> Vec<&'static str> {
        rb::Z_NAMES.to_vec()
    }

    /// The base parameters, SI, by name.
    #[getter]
    fn params(&self) -> HashMap<&'static str, f64> {
        Params::NAMES
            .iter()
            .copied()
            .zip(self.m.params().to_array())
            .collect()
    }

    /// The derived parameters (computed from the base ones), SI, by name.
    #[getter]
    fn derived(&self) -> HashMap<&'static str, f64> {
        Params::DERIVED_NAMES
            .iter()
            .copied()
            .zip(self.m.params().derived())
            .collect()
    }

    /// The spec's static pose, shape (12,).
    fn static_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        shaped(py, self.m.static_pose().to_vec(), 1, &[N_Y], true)
    }

    /// The mass matrix M(y): (11, 11) for y of shape (12,), (n, 11, 11)
    /// for (n, 12). With `out` (a C-contiguous float64 array of that
    /// shape) the result is written there, as NumPy's ufuncs do: for a
    /// million states that saves mapping a fresh gigabyte.
    #[pyo3(signature = (y, out=None))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        y: PyReadonlyArrayDyn<'py, f64>,
        out: Option<Bound<'py, PyArrayDyn<f64>>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (ys, single) = states(&y, N_Y, "y")?;
        let n = ys.nrows();
        let mut shape = if single { vec![] } else { vec![n] };
        shape.extend([N_Z, N_Z]);
        let out = match out {
            Some(o) if o.shape() == shape.as_slice() && o.is_c_contiguous() => o,
            Some(o) => {
                return Err(PyValueError::new_err(format!(
                    "`out` has shape {:?}{}: expected a C-contiguous array of shape {shape:?}",
                    o.shape(),
                    if o.is_c_contiguous() {
                        ""
                    } else {
                        " (not C-contiguous)"
                    }
                )));
            }
            // Uninitialised is fine: every entry is written below.
            None => unsafe { PyArrayDyn::<f64>::new(py, shape, false) },
        };
        {
            let mut rw = out.readwrite();
            let dst = rw.as_slice_mut().expect("C-contiguous");
            let m = &self.m;
            py.detach(|| {
                let mut mm = [[0.0; N_Z]; N_Z];
                for (i, chunk) in dst.chunks_exact_mut(N_Z * N_Z).enumerate() {
                    rb::mass_matrix(m, &row::<N_Y>(&ys, i), &mut mm);
                    chunk.copy_from_slice(mm.as_flattened());
                }
            });
        }
        Ok(out)
    }

    /// M, q_app, q_gyro and q_grav in one pass: a dict of arrays.
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        y: PyReadonlyArrayDyn<'py, f64>,
        z: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (ys, zs, single) = paired(&y, &z)?;
        let n = ys.nrows();
        let m = &self.m;
        let (mm_all, q) = py.detach(|| {
            let mut mm_all = Vec::with_capacity(n * N_Z * N_Z);
            let mut q = [
                Vec::with_capacity(n * N_Z),
                Vec::with_capacity(n * N_Z),
                Vec::with_capacity(n * N_Z),
            ];
            let mut mm = [[0.0; N_Z]; N_Z];
            let (mut qa, mut qg, mut qw) = ([0.0; N_Z], [0.0; N_Z], [0.0; N_Z]);
            for i in 0..n {
                rb::dynamics(
                    m,
                    &row::<N_Y>(&ys, i),
                    &row::<N_Z>(&zs, i),
                    &mut mm,
                    &mut qa,
                    &mut qg,
                    &mut qw,
                );
                mm_all.extend(mm.iter().flatten());
                q[0].extend(qa);
                q[1].extend(qg);
                q[2].extend(qw);
            }
            (mm_all, q)
        });
        let d = PyDict::new(py);
        d.set_item("M", shaped(py, mm_all, n, &[N_Z, N_Z], single))?;
        let [qa, qg, qw] = q;
        d.set_item("q_app", shaped(py, qa, n, &[N_Z], single))?;
        d.set_item("q_gyro", shaped(py, qg, n, &[N_Z], single))?;
        d.set_item("q_grav", shaped(py, qw, n, &[N_Z], single))?;
        Ok(d)
    }

    /// ydot(y, z): (12,) or (n, 12).
    fn ydot<'py>(
        &self,
        py: Python<'py>,
        y: PyReadonlyArrayDyn<'py, f64>,
        z: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (ys, zs, single) = paired(&y, &z)?;
        let n = ys.nrows();
        let mut out = Vec::with_capacity(n * N_Y);
        let mut yd = [0.0; N_Y];
        for i in 0..n {
            rb::ydot(&self.m, &row::<N_Y>(&ys, i), &row::<N_Z>(&zs, i), &mut yd);
            out.extend(yd);
        }
        Ok(shaped(py, out, n, &[N_Y], single))
    }

    /// Every generated function by name: a dict of its summary, thesis
    /// equation, inputs and outputs (name, shape, doc). Each is a method of
    /// the model (`m.J_vz_C(y)`, `m.tyre_H4(y, z, n)`), batched like
    /// `mass_matrix`.
    #[getter]
    fn functions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for f in &rb::FUNCTIONS {
            let args = |list: &[rb::Arg]| -> PyResult<Bound<'py, PyList>> {
                let l = PyList::empty(py);
                for a in list {
                    let e = PyDict::new(py);
                    e.set_item("name", a.name)?;
                    e.set_item("shape", PyTuple::new(py, a.shape)?)?;
                    e.set_item("doc", a.doc)?;
                    l.append(e)?;
                }
                Ok(l)
            };
            let e = PyDict::new(py);
            e.set_item("summary", f.summary)?;
            e.set_item("equation", f.equation)?;
            e.set_item("inputs", args(f.inputs)?)?;
            e.set_item("outputs", args(f.outputs)?)?;
            d.set_item(f.name, e)?;
        }
        Ok(d)
    }

    /// The generated function `name` as a callable bound to this model
    /// (Python asks here only for names that are not methods).
    fn __getattr__(slf: Bound<'_, Self>, name: &str) -> PyResult<Function> {
        match rb::function(name) {
            Some(f) => Ok(Function {
                model: slf.unbind(),
                f,
            }),
            None => Err(pyo3::exceptions::PyAttributeError::new_err(format!(
                "Model has no attribute or generated function `{name}`: {}",
                model_spec::closest(
                    name,
                    rb::FUNCTIONS.iter().map(|f| f.name),
                    "generated function"
                )
            ))),
        }
    }

    fn __dir__(slf: Bound<'_, Self>) -> PyResult<Vec<String>> {
        let mut names: Vec<String> = slf
            .get_type()
            .dir()?
            .iter()
            .map(|n| n.extract::<String>())
            .collect::<PyResult<_>>()?;
        names.extend(rb::FUNCTIONS.iter().map(|f| f.name.to_string()));
        Ok(names)
    }

    /// Positions of the named points (C1, C2, IMU, H1, G3, V1) in inertial
    /// axes: a dict of (3,) or (n, 3) arrays.
    fn point_positions<'py>(
        &self,
        py: Python<'py>,
        y: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (ys, single) = states(&y, N_Y, "y")?;
        let n = ys.nrows();
        let d = PyDict::new(py);
        for (name, f) in rb::POINT_NAMES.iter().zip(rb::POINT_POSITIONS) {
            let mut out = Vec::with_capacity(n * 3);
            let mut r = [0.0; 3];
            for i in 0..n {
                f(&self.m, &row::<N_Y>(&ys, i), &mut r);
                out.extend(r);
            }
            d.set_item(*name, shaped(py, out, n, &[3], single))?;
        }
        Ok(d)
    }
}

/// The names of a function's arguments, comma-separated.
fn arg_names(list: &[rb::Arg]) -> String {
    list.iter().map(|a| a.name).collect::<Vec<_>>().join(", ")
}

/// A generated function bound to its model: `f(*inputs, **inputs)` with
/// each input of shape (len,) for one state or (n, len) for n (the
/// batched ones must agree on n; an unbatched one is used for every
/// state); returns the output array, (shape) or (n, shape), or a dict of
/// them by name when the function has several.
#[pyclass(module = "bike_aim", frozen)]
struct Function {
    model: Py<Model>,
    f: &'static rb::Function,
}

#[pymethods]
impl Function {
    #[getter]
    fn __name__(&self) -> &'static str {
        self.f.name
    }

    /// The function's documentation: summary, thesis equation, inputs and
    /// outputs with shapes and units.
    #[getter]
    fn doc(&self) -> String {
        let args = |list: &[rb::Arg]| {
            list.iter()
                .map(|a| format!("    {} {:?}: {}", a.name, a.shape, a.doc))
                .collect::<Vec<_>>()
                .join("\n")
        };
        format!(
            "{}\n\nThesis: {}.\n\nInputs:\n{}\nOutputs:\n{}",
            self.f.summary,
            self.f.equation,
            args(self.f.inputs),
            args(self.f.outputs)
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "<bike_aim generated function {}({}) -> {}>",
            self.f.name,
            arg_names(self.f.inputs),
            arg_names(self.f.outputs)
        )
    }

    #[pyo3(signature = (*args, **kwargs))]
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        args: &Bound<'py, PyTuple>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Py<PyAny>> {
        let f = self.f;
        let name = f.name;
        if args.len() > f.inputs.len() {
            return Err(PyTypeError::new_err(format!(
                "{name}() takes {} inputs ({}), got {}",
                f.inputs.len(),
                arg_names(f.inputs),
                args.len()
            )));
        }
        let mut given: Vec<Option<Bound<'py, PyAny>>> = args.iter().map(Some).collect();
        given.resize(f.inputs.len(), None);
        for (k, v) in kwargs.into_iter().flatten() {
            let k: String = k.extract()?;
            match f.inputs.iter().position(|a| a.name == k) {
                Some(j) if given[j].is_some() => {
                    return Err(PyTypeError::new_err(format!("{name}() got `{k}` twice")));
                }
                Some(j) => given[j] = Some(v),
                None => {
                    return Err(PyTypeError::new_err(format!(
                        "{name}() has no input `{k}` (its inputs: {})",
                        arg_names(f.inputs)
                    )));
                }
            }
        }
        // Each input as a C-contiguous float64 array, checked against its
        // length, batched or not.
        let numpy = py.import("numpy")?;
        let mut arrays = Vec::with_capacity(f.inputs.len());
        let mut n: Option<usize> = None;
        for (a, g) in f.inputs.iter().zip(given) {
            let g = g.ok_or_else(|| {
                PyTypeError::new_err(format!("{name}() misses the input `{}`", a.name))
            })?;
            let arr = numpy
                .call_method1("ascontiguousarray", (g, "float64"))?
                .extract::<PyReadonlyArrayDyn<'py, f64>>()?;
            let len = a.len();
            let batch = match arr.shape() {
                [l] if *l == len => None,
                [k, l] if *l == len => Some(*k),
                shape => {
                    return Err(PyValueError::new_err(format!(
                        "{name}(): `{}` has shape {shape:?}: expected ({len},) for one state or (n, {len}) for n states",
                        a.name
                    )));
                }
            };
            if let Some(k) = batch {
                match n {
                    Some(m) if m != k => {
                        return Err(PyValueError::new_err(format!(
                            "{name}(): `{}` holds {k} states, the inputs before it {m}",
                            a.name
                        )));
                    }
                    _ => n = Some(k),
                }
            }
            arrays.push((arr, batch.is_some()));
        }
        let count = n.unwrap_or(1);
        let outputs: Vec<Bound<'py, PyArrayDyn<f64>>> = f
            .outputs
            .iter()
            .map(|o| {
                let mut shape: Vec<usize> = n.into_iter().collect();
                shape.extend_from_slice(o.shape);
                PyArrayDyn::<f64>::zeros(py, shape, false)
            })
            .collect();
        {
            let ins: Vec<(&[f64], usize)> = arrays
                .iter()
                .zip(f.inputs)
                .map(|((arr, batched), a)| {
                    let s = arr.as_slice().expect("C-contiguous");
                    (s, if *batched { a.len() } else { 0 })
                })
                .collect();
            let mut rws: Vec<_> = outputs.iter().map(|o| o.readwrite()).collect();
            let mut outs: Vec<(&mut [f64], usize)> = rws
                .iter_mut()
                .zip(f.outputs)
                .map(|(rw, a)| (rw.as_slice_mut().expect("C-contiguous"), a.len()))
                .collect();
            let model = &self.model.get().m;
            py.detach(|| -> Result<(), String> {
                for i in 0..count {
                    let x: Vec<&[f64]> = ins
                        .iter()
                        .zip(f.inputs)
                        .map(|((s, step), a)| &s[i * step..i * step + a.len()])
                        .collect();
                    let mut o: Vec<&mut [f64]> = outs
                        .iter_mut()
                        .map(|(s, len)| &mut s[i * *len..(i + 1) * *len])
                        .collect();
                    f.call(model, &x, &mut o)?;
                }
                Ok(())
            })
            .map_err(PyValueError::new_err)?;
        }
        if outputs.len() == 1 {
            return Ok(outputs.into_iter().next().expect("one").into_any().unbind());
        }
        let d = PyDict::new(py);
        for (a, o) in f.outputs.iter().zip(outputs) {
            d.set_item(a.name, o)?;
        }
        Ok(d.into_any().unbind())
    }
}

/// Races the built-in bike (the nominal one) `laps` laps of circuit
/// `track` (a built-in name or a TUMFTM centre-line CSV) with the rider's
/// variation of `seed`: `log`, a dict of arrays at 100 Hz (`t`, `lap`,
/// `lap_time`, every y and z by name, `track_s`, `track_n`, `distance`;
/// `pandas.DataFrame(r["log"])`), and `lap_times`, `race_time` and
/// `planned_lap_time`. A race that stops (capsize, off track) raises
/// RuntimeError with the stop's cause.
#[pyfunction]
#[pyo3(signature = (track="Catalunya", laps=1, seed=1))]
fn simulate<'py>(
    py: Python<'py>,
    track: &str,
    laps: u32,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    if laps == 0 {
        return Err(PyValueError::new_err("laps must be at least 1"));
    }
    let mut race = sim::race::setup::Race::new(track, seed)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let planned = race.rider.plan.time;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 3 + N_Y + N_Z + 3];
    let result = py.detach(|| {
        race.run(
            laps,
            &sim::race::Settings::default(),
            &mut |s| {
                let row = [s.time, s.lap as f64, s.lap_time]
                    .into_iter()
                    .chain(s.state.y)
                    .chain(s.state.z)
                    .chain([s.track_s, s.track_n, s.distance]);
                for (c, v) in cols.iter_mut().zip(row) {
                    c.push(v);
                }
            },
            &mut |_| {},
        )
    });
    let finished =
        result.map_err(|stop| pyo3::exceptions::PyRuntimeError::new_err(stop.to_string()))?;
    let names = ["t", "lap", "lap_time"]
        .into_iter()
        .chain(rb::Y_NAMES)
        .chain(rb::Z_NAMES)
        .chain(["track_s", "track_n", "distance"]);
    let log = PyDict::new(py);
    for (name, col) in names.zip(cols) {
        log.set_item(name, col.into_pyarray(py))?;
    }
    let d = PyDict::new(py);
    d.set_item("log", log)?;
    d.set_item("lap_times", finished.lap_times)?;
    d.set_item("race_time", finished.time)?;
    d.set_item("planned_lap_time", planned)?;
    Ok(d)
}

/// Identifies the AIM loads of a logger file (any format `bike-aim
/// identify` reads) with the built-in bike and no error budget: the
/// report's content as a JSON string (fits, sensor zeros, representative
/// lap, reconstruction, warnings, parameters); `bike_aim.identify` turns it
/// into a dict. `method` is "reconstruction" or "closure". Fails (ValueError)
/// where the command fails without `--force`, with its message.
#[pyfunction]
#[pyo3(signature = (path, method="reconstruction"))]
fn identify_json(py: Python<'_>, path: std::path::PathBuf, method: &str) -> PyResult<String> {
    let method = match method {
        "reconstruction" => identify::pipeline::Method::Reconstruction,
        "closure" => identify::pipeline::Method::Closure,
        other => {
            return Err(PyValueError::new_err(format!(
                "method `{other}`: expected \"reconstruction\" or \"closure\""
            )));
        }
    };
    let v = py
        .detach(|| bike_aim::commands::identify::identify_json(&path, method))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(v.to_string())
}

#[pymodule]
fn _bike_aim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(identify_json, m)?)?;
    m.add_class::<Model>()?;
    m.add_class::<Function>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    Ok(())
}
