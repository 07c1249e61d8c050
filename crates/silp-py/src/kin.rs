//! Python view of `silp-kin`: the `Robot` class.

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use silp_kin::{f_a, full_joints, RobotModel, STATE_DIM};

use crate::arrays::{as_f64, check_finite, rows};
use crate::errors::{kin_err, shape_err};

/// The UR5e model (gripper held down): FK, IK, Jacobian, f_s and f_a.
#[pyclass(module = "silp._silp", frozen)]
pub struct Robot {
    pub(crate) inner: RobotModel,
}

fn to_3(s: &[f64]) -> [f64; 3] {
    [s[0], s[1], s[2]]
}

fn out_rows<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    n: usize,
    w: usize,
    batched: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_vec(py, data);
    if batched {
        Ok(flat.reshape([n, w])?.into_any())
    } else {
        Ok(flat.into_any())
    }
}

#[pymethods]
impl Robot {
    /// Loads the robot.
    ///
    /// Args:
    ///     urdf: path to a URDF; the shipped UR5e model when None.
    ///     tool_length: flange to TCP distance in metres (default 0.235).
    ///
    /// Raises:
    ///     UrdfNotFoundError: the file cannot be read.
    ///     UrdfError: the URDF is malformed or unsupported (names the element).
    #[new]
    #[pyo3(signature = (urdf=None, tool_length=None))]
    fn new(urdf: Option<std::path::PathBuf>, tool_length: Option<f64>) -> PyResult<Self> {
        let mut m = match urdf {
            Some(p) => RobotModel::from_urdf_file(p).map_err(kin_err)?,
            None => RobotModel::default(),
        };
        if let Some(t) = tool_length {
            m = m.with_tool_length(t).map_err(kin_err)?;
        }
        Ok(Self { inner: m })
    }

    /// Names of the link frames, root first.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.inner.link_names().to_vec()
    }

    /// Names of the six revolute joints.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names().to_vec()
    }

    /// Limits of the three active joints as a (3, 2) array of (lower, upper) in rad.
    #[getter]
    fn active_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let l = self.inner.active_limits();
        let v: Vec<f64> = l.iter().flat_map(|l| [l.lower, l.upper]).collect();
        PyArray1::from_vec(py, v).reshape([3, 2])
    }

    /// Six joint angles for active joints with the gripper down: (3,) -> (6,), (N, 3) -> (N, 6).
    ///
    /// Raises:
    ///     ShapeError: not (3,) or (N, 3).  NonFiniteError: NaN or inf in `joints`.
    fn full_joints<'py>(
        &self,
        py: Python<'py>,
        joints: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = as_f64(joints, "joints")?;
        let (n, b, s) = rows(&a, "joints", 3)?;
        check_finite("joints", s, 3)?;
        let out: Vec<f64> = s
            .chunks_exact(3)
            .flat_map(|j| full_joints(&to_3(j)))
            .collect();
        out_rows(py, out, n, 6, b)
    }

    /// Homogeneous 4x4 transforms of every link frame for six joint angles: (6,) -> (L, 4, 4).
    ///
    /// Raises:
    ///     ShapeError: `q` is not of shape (6,).  NonFiniteError: NaN or inf in `q`.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let a = as_f64(q, "q")?;
        let (n, b, s) = rows(&a, "q", 6)?;
        if n != 1 || b {
            return Err(shape_err("q", "(6,)", &[n, 6]));
        }
        check_finite("q", s, 6)?;
        let q: [f64; 6] = std::array::from_fn(|k| s[k]);
        let frames = self.inner.fk_frames(&q);
        let mut out = Vec::with_capacity(frames.len() * 16);
        for f in &frames {
            let m = f.to_homogeneous();
            for r in 0..4 {
                for c in 0..4 {
                    out.push(m[(r, c)]);
                }
            }
        }
        PyArray1::from_vec(py, out).reshape([frames.len(), 4, 4])
    }

    /// TCP position with the gripper down: (3,) -> (3,), (N, 3) -> (N, 3).
    fn tcp<'py>(&self, py: Python<'py>, joints: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let a = as_f64(joints, "joints")?;
        let (n, b, s) = rows(&a, "joints", 3)?;
        check_finite("joints", s, 3)?;
        let out: Vec<f64> = s
            .chunks_exact(3)
            .flat_map(|j| self.inner.tcp_position(&to_3(j)))
            .collect();
        out_rows(py, out, n, 3, b)
    }

    /// All gripper-down IK branches within limits for a TCP position.
    ///
    /// Returns:
    ///     (K, 3) array of active joints, K in 0..=4, front branches first, elbow up first.
    fn ik<'py>(
        &self,
        py: Python<'py>,
        position: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = as_f64(position, "position")?;
        let (n, b, s) = rows(&a, "position", 3)?;
        if n != 1 || b {
            return Err(shape_err("position", "(3,)", &[n, 3]));
        }
        let sols = self.inner.ik_gripper_down(&to_3(s)).map_err(kin_err)?;
        let k = sols.len();
        let v: Vec<f64> = sols.iter().flat_map(|x| x.joints).collect();
        PyArray1::from_vec(py, v).reshape([k, 3])
    }

    /// Jacobian of the TCP position in the active joints, (3,) -> (3, 3).
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        joints: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = as_f64(joints, "joints")?;
        let (n, b, s) = rows(&a, "joints", 3)?;
        if n != 1 || b {
            return Err(shape_err("joints", "(3,)", &[n, 3]));
        }
        check_finite("joints", s, 3)?;
        let j = self.inner.tcp_jacobian(&to_3(s));
        PyArray1::from_vec(py, j.iter().flatten().copied().collect()).reshape([3, 3])
    }

    /// The paper's transition f_s(s, a): (15,),(3,) -> (15,) or batched (N, 15),(N, 3) -> (N, 15).
    fn f_s<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let sa = as_f64(state, "state")?;
        let aa = as_f64(action, "action")?;
        let (n, b, s) = rows(&sa, "state", STATE_DIM)?;
        let (m, _, a) = rows(&aa, "action", 3)?;
        if m != n {
            return Err(shape_err("action", &format!("({n}, 3)"), &[m, 3]));
        }
        check_finite("state", s, STATE_DIM)?;
        check_finite("action", a, 3)?;
        let mut out = Vec::with_capacity(n * STATE_DIM);
        for (si, ai) in s.chunks_exact(STATE_DIM).zip(a.chunks_exact(3)) {
            let st: [f64; STATE_DIM] = std::array::from_fn(|k| si[k]);
            out.extend_from_slice(&self.inner.f_s(&st, &to_3(ai)));
        }
        out_rows(py, out, n, STATE_DIM, b)
    }

    /// The action model f_a(s, s') = (j' - j) / 0.125 (may leave [-1, 1]).
    fn f_a<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        next_state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let sa = as_f64(state, "state")?;
        let na = as_f64(next_state, "next_state")?;
        let (n, b, s) = rows(&sa, "state", STATE_DIM)?;
        let (m, _, s2) = rows(&na, "next_state", STATE_DIM)?;
        if m != n {
            return Err(shape_err(
                "next_state",
                &format!("({n}, {STATE_DIM})"),
                &[m, STATE_DIM],
            ));
        }
        check_finite("state", s, STATE_DIM)?;
        check_finite("next_state", s2, STATE_DIM)?;
        let out: Vec<f64> = s
            .chunks_exact(STATE_DIM)
            .zip(s2.chunks_exact(STATE_DIM))
            .flat_map(|(x, y)| f_a(x, y))
            .collect();
        out_rows(py, out, n, 3, b)
    }
}
