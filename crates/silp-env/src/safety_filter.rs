//! The safety filter: a QP (solved by clarabel) that returns the action closest to the
//! policy's while keeping every arm shape at least `margin` from the obstacle and the
//! table, and the TCP `workspace_margin` inside the workspace, in the model linearised at
//! the current state. Not in the paper; see docs/DESIGN.md §Safety filter.
//!
//! With `Δj = s·u` (`s` = 0.125 rad, [`silp_kin::ACTION_SCALE`]), each near shape gives
//! `d + ∇d·s·u ≥ margin`, where `d` is parry's signed distance and
//! `∇d = n·∂p/∂j` (witness point `p` on the arm, unit normal `n` from the other body to the
//! arm); each near workspace face gives `±(ee + s·J u)_k ≥ bound ± margin`. The QP is
//!
//! ```text
//! minimise ½‖u − a‖²   subject to   G u ≥ h,   −1 ≤ u ≤ 1.
//! ```
//!
//! Constraints that no `u` in the bounds can violate (`h ≤ −‖g‖₁`), and those no `u` can
//! change (`‖g‖₁ < 0.1 mm`, [`MIN_STEERABLE`]), are dropped; if the
//! policy's action already satisfies the rest it is returned unchanged and no QP is
//! solved. **Fallback**: when the QP is infeasible (e.g. the state is already closer
//! than the margin and one step cannot restore it), or clarabel cannot finish it (max
//! iterations, insufficient progress, numerical error: seen near infeasibility), the
//! filter solves the relaxed QP
//! `minimise ½‖u − a‖² + ½ρ‖σ‖²` s.t. `G u + σ ≥ h, σ ≥ 0` (always feasible), returns
//! its action, and reports [`FilterOutcome::Relaxed`] with the largest violation.
//! Last, the chosen step is checked with the exact model (the env's collision and
//! workspace test): the linearisation misses curvature (up to ~1 cm per full-speed step),
//! so a step that would still collide is scaled back by 1/2, 1/4, 1/8 or to 0 (stay) and
//! reported as [`FilterOutcome::Backtracked`].
//! A failure of the relaxed QP is an error ([`EnvError::SafetyFilter`]), never a
//! silent zero action.

#[cfg(feature = "safety-filter")]
use clarabel::algebra::CscMatrix;
#[cfg(feature = "safety-filter")]
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use silp_kin::ACTION_SCALE;

use crate::collision::ArmCollision;
use crate::error::{EnvError, Result};
use crate::workspace::Aabb;

/// Constraints whose distance no action in the bounds changes by this much (m) are left
/// out: the base, the shoulder and points on the pan axis cannot be steered, and keeping
/// them made the QP infeasible whenever the obstacle stood next to the base. The exact
/// check after the QP still guards every step.
pub const MIN_STEERABLE: f64 = 1e-4;

/// Settings of the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyFilterConfig {
    /// Clearance kept between every arm shape and the obstacle / table (m).
    pub margin: f64,
    /// Clearance kept between the TCP and the workspace faces (m).
    pub workspace_margin: f64,
    /// Shapes farther than this from anything are ignored (m); must exceed the margins.
    pub activation: f64,
    /// Weight ρ of the squared violations in the relaxed fallback QP.
    pub slack_weight: f64,
}

impl Default for SafetyFilterConfig {
    fn default() -> Self {
        Self {
            margin: 0.02,
            workspace_margin: 0.01,
            activation: 0.2,
            slack_weight: 1e6,
        }
    }
}

impl SafetyFilterConfig {
    /// Checks every value; errors name the setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, v: f64, reason| {
            Err(EnvError::InvalidConfig {
                field,
                value: v.to_string(),
                reason,
            })
        };
        if cfg!(not(feature = "safety-filter")) {
            return bad(
                "safety_filter",
                self.margin,
                "needs silp-env's `safety-filter` feature (the QP solver), off in this build",
            );
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return bad("safety margin", self.margin, "must be finite and >= 0");
        }
        if !(self.workspace_margin.is_finite() && self.workspace_margin >= 0.0) {
            return bad(
                "safety workspace_margin",
                self.workspace_margin,
                "must be finite and >= 0",
            );
        }
        // A margin that reaches the activation distance is the margin's fault (the setting
        // a user changes), so the message names it.
        for (field, m) in [
            ("safety margin", self.margin),
            ("safety workspace_margin", self.workspace_margin),
        ] {
            if self.activation.is_finite() && m >= self.activation {
                return Err(EnvError::InvalidConfig {
                    field,
                    value: format!("{m} (activation distance {})", self.activation),
                    reason: "must be smaller than the activation distance",
                });
            }
        }
        if !(self.activation.is_finite()
            && self.activation > self.margin.max(self.workspace_margin))
        {
            return bad(
                "safety activation",
                self.activation,
                "must be finite and larger than the margins",
            );
        }
        if !(self.slack_weight.is_finite() && self.slack_weight > 0.0) {
            return bad(
                "safety slack_weight",
                self.slack_weight,
                "must be finite and > 0",
            );
        }
        Ok(())
    }
}

/// What a linear constraint protects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintKind {
    /// Arm shape vs the obstacle box.
    Obstacle {
        /// Shape index.
        shape: usize,
    },
    /// Arm shape vs the table.
    Table {
        /// Shape index.
        shape: usize,
    },
    /// TCP vs a workspace face (`axis` 0..3, `upper` face or lower).
    Workspace {
        /// Axis.
        axis: usize,
        /// Upper face.
        upper: bool,
    },
}

/// One linearised constraint `g·u ≥ h` on the action `u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearConstraint {
    /// Gradient in action units.
    pub g: [f64; 3],
    /// Bound.
    pub h: f64,
    /// Current clearance above the margin (m): `−h`.
    pub slack: f64,
    /// What it protects.
    pub kind: ConstraintKind,
}

impl LinearConstraint {
    /// `g·u − h`: ≥ 0 when `u` satisfies it.
    pub fn residual(&self, u: &[f64; 3]) -> f64 {
        self.g[0] * u[0] + self.g[1] * u[1] + self.g[2] * u[2] - self.h
    }
}

/// How the filter treated an action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterOutcome {
    /// The action already kept every margin: returned as is (no QP solved).
    Unchanged,
    /// The QP moved the action to the nearest one that keeps the margins.
    Projected,
    /// The QP was infeasible; the relaxed QP's action violates some margin by at most
    /// `violation` (m, in the linearised model).
    Relaxed {
        /// Largest linearised constraint violation.
        violation: f64,
    },
    /// The QP's action would still have collided in the exact model; it was multiplied by
    /// `scale` (1/2, 1/4, 1/8, or 0: stay) to the first step that does not.
    Backtracked {
        /// Factor applied to the QP's action.
        scale: f64,
    },
}

/// The filter's answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Filtered {
    /// The action to execute.
    pub action: [f64; 3],
    /// How it was obtained.
    pub outcome: FilterOutcome,
    /// Constraints in the QP (after dropping the redundant ones).
    pub constraints: usize,
}

/// The QP safety filter (stateless apart from its settings).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SafetyFilter {
    /// Its settings.
    pub cfg: SafetyFilterConfig,
}

impl SafetyFilter {
    /// A filter with checked settings.
    pub fn new(cfg: SafetyFilterConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(Self { cfg })
    }

    /// The linearised constraints at `joints` that some action in the bounds could violate.
    pub fn constraints(
        &self,
        arm: &ArmCollision,
        joints: &[f64; 3],
        obstacle: &Aabb,
        workspace: &Aabb,
    ) -> Vec<LinearConstraint> {
        let c = &self.cfg;
        let mut out = Vec::new();
        let near = arm.proximities(joints, obstacle, c.activation);
        let points: Vec<(usize, [f64; 3])> = near.iter().map(|p| (p.link, p.point)).collect();
        let jacs = arm.point_jacobians(joints, &points);
        for (p, jac) in near.iter().zip(&jacs) {
            let g: [f64; 3] = std::array::from_fn(|k| {
                ACTION_SCALE * (0..3).map(|i| p.normal[i] * jac[i][k]).sum::<f64>()
            });
            let kind = if p.table {
                ConstraintKind::Table { shape: p.shape }
            } else {
                ConstraintKind::Obstacle { shape: p.shape }
            };
            let h = c.margin - p.distance;
            out.push(LinearConstraint {
                g,
                h,
                slack: -h,
                kind,
            });
        }
        let robot = arm.robot();
        let ee = robot.tcp_position(joints);
        let jac = robot.tcp_jacobian(joints);
        for axis in 0..3 {
            let row: [f64; 3] = std::array::from_fn(|k| ACTION_SCALE * jac[axis][k]);
            // lower face: ee + row·u ≥ min + m ; upper face: −ee − row·u ≥ −(max − m)
            let lo = workspace.min[axis] + c.workspace_margin - ee[axis];
            let hi = ee[axis] - (workspace.max[axis] - c.workspace_margin);
            if -lo < c.activation {
                out.push(LinearConstraint {
                    g: row,
                    h: lo,
                    slack: -lo,
                    kind: ConstraintKind::Workspace { axis, upper: false },
                });
            }
            if -hi < c.activation {
                out.push(LinearConstraint {
                    g: row.map(|v| -v),
                    h: hi,
                    slack: -hi,
                    kind: ConstraintKind::Workspace { axis, upper: true },
                });
            }
        }
        out.retain(|k| {
            let reach = k.g[0].abs() + k.g[1].abs() + k.g[2].abs();
            // redundant: no action in the bounds can violate it; unsteerable: no action can
            // change the distance by 0.1 mm (the base, the shoulder, points on the pan axis)
            k.h > -reach && reach >= MIN_STEERABLE
        });
        out
    }

    /// Filters `action` (entries in `[−1, 1]`, finite) at `joints`: the QP on the
    /// linearised model, then a check of the resulting step with the exact model (the
    /// env's own collision and workspace test); if that step would still collide (the
    /// linearisation misses curvature, up to ~1 cm per step at full speed), the action is
    /// scaled back by 1/2, 1/4, 1/8, then 0 (stay, always valid where the env keeps the
    /// arm) and reported as [`FilterOutcome::Backtracked`].
    pub fn filter(
        &self,
        arm: &ArmCollision,
        joints: &[f64; 3],
        action: &[f64; 3],
        obstacle: &Aabb,
        workspace: &Aabb,
    ) -> Result<Filtered> {
        let f = self.filter_linearised(arm, joints, action, obstacle, workspace)?;
        let valid = |u: &[f64; 3]| {
            let next = arm.robot().step_joints(joints, u);
            workspace.contains(&arm.robot().tcp_position(&next))
                && !arm.check(&next, obstacle).is_collision()
        };
        if valid(&f.action) {
            return Ok(f);
        }
        for scale in [0.5, 0.25, 0.125] {
            let u = f.action.map(|v| v * scale);
            if valid(&u) {
                return Ok(Filtered {
                    action: u,
                    outcome: FilterOutcome::Backtracked { scale },
                    ..f
                });
            }
        }
        Ok(Filtered {
            action: [0.0; 3],
            outcome: FilterOutcome::Backtracked { scale: 0.0 },
            ..f
        })
    }

    /// The QP (or its relaxation) on the linearised model, without the final check.
    fn filter_linearised(
        &self,
        arm: &ArmCollision,
        joints: &[f64; 3],
        action: &[f64; 3],
        obstacle: &Aabb,
        workspace: &Aabb,
    ) -> Result<Filtered> {
        if let Some(i) = action.iter().position(|v| !v.is_finite() || v.abs() > 1.0) {
            return Err(EnvError::SafetyFilter {
                reason: format!(
                    "action entry [{i}] = {} is not a finite value in [-1, 1]",
                    action[i]
                ),
            });
        }
        if let Some(i) = joints.iter().position(|v| !v.is_finite()) {
            return Err(EnvError::SafetyFilter {
                reason: format!("joint [{i}] = {} is not finite", joints[i]),
            });
        }
        let cons = self.constraints(arm, joints, obstacle, workspace);
        if cons.iter().all(|k| k.residual(action) >= 0.0) {
            return Ok(Filtered {
                action: *action,
                outcome: FilterOutcome::Unchanged,
                constraints: cons.len(),
            });
        }
        match solve_qp(action, &cons, None)? {
            Some(u) => Ok(Filtered {
                action: u,
                outcome: FilterOutcome::Projected,
                constraints: cons.len(),
            }),
            None => {
                let u = solve_qp(action, &cons, Some(self.cfg.slack_weight))?.ok_or_else(|| {
                    EnvError::SafetyFilter {
                        reason: "relaxed QP reported infeasible (cannot happen)".into(),
                    }
                })?;
                let violation = cons.iter().map(|k| -k.residual(&u)).fold(0.0f64, f64::max);
                Ok(Filtered {
                    action: u,
                    outcome: FilterOutcome::Relaxed { violation },
                    constraints: cons.len(),
                })
            }
        }
    }
}

/// Without the `safety-filter` feature there is no solver: [`SafetyFilterConfig::validate`]
/// rejects every filter, so this is reached only by a filter built around the check.
#[cfg(not(feature = "safety-filter"))]
fn solve_qp(
    _a: &[f64; 3],
    _cons: &[LinearConstraint],
    _slack: Option<f64>,
) -> Result<Option<[f64; 3]>> {
    Err(EnvError::SafetyFilter {
        reason: "silp-env was built without its `safety-filter` feature (clarabel)".into(),
    })
}

/// Solves `min ½‖u − a‖² (+ ½ρ‖σ‖²)` s.t. `g_k·u (+ σ_k) ≥ h_k`, `|u| ≤ 1` (`σ ≥ 0`).
/// `Ok(None)`: infeasible (only without slacks).
#[cfg(feature = "safety-filter")]
fn solve_qp(
    a: &[f64; 3],
    cons: &[LinearConstraint],
    slack: Option<f64>,
) -> Result<Option<[f64; 3]>> {
    let m = cons.len();
    let n = 3 + if slack.is_some() { m } else { 0 };
    // rows of A (A x + s = b, s ≥ 0): −g·u − σ ≤ −h ; −σ ≤ 0 ; u ≤ 1 ; −u ≤ 1
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::with_capacity(2 * m + 6);
    for (k, c) in cons.iter().enumerate() {
        let mut r = vec![0.0; n];
        r[..3].copy_from_slice(&c.g.map(|v| -v));
        if slack.is_some() {
            r[3 + k] = -1.0;
        }
        rows.push((r, -c.h));
    }
    if slack.is_some() {
        for k in 0..m {
            let mut r = vec![0.0; n];
            r[3 + k] = -1.0;
            rows.push((r, 0.0));
        }
    }
    for i in 0..3 {
        for sign in [1.0, -1.0] {
            let mut r = vec![0.0; n];
            r[i] = sign;
            rows.push((r, 1.0));
        }
    }
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for col in 0..n {
        for (ri, (r, _)) in rows.iter().enumerate() {
            if r[col] != 0.0 {
                rowval.push(ri);
                nzval.push(r[col]);
            }
        }
        colptr.push(rowval.len());
    }
    let a_mat = CscMatrix::new(rows.len(), n, colptr, rowval, nzval);
    let b: Vec<f64> = rows.iter().map(|(_, v)| *v).collect();
    let p_diag: Vec<f64> = (0..n)
        .map(|i| if i < 3 { 1.0 } else { slack.unwrap_or(1.0) })
        .collect();
    let p_mat = CscMatrix::new(n, n, (0..=n).collect(), (0..n).collect(), p_diag);
    let mut q = vec![0.0; n];
    q[..3].copy_from_slice(&a.map(|v| -v));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| EnvError::SafetyFilter {
            reason: format!("settings: {e}"),
        })?;
    let cones = [SupportedConeT::NonnegativeConeT(rows.len())];
    let mut solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings).map_err(|e| {
        EnvError::SafetyFilter {
            reason: format!("QP setup: {e}"),
        }
    })?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let u: [f64; 3] = std::array::from_fn(|i| sol.x[i]);
            // remove the solver's round-off at the bounds (tolerance 1e-8 scale)
            if let Some(i) = u
                .iter()
                .position(|v| !v.is_finite() || v.abs() > 1.0 + 1e-6)
            {
                return Err(EnvError::SafetyFilter {
                    reason: format!("QP solution entry [{i}] = {} is outside [-1, 1]", u[i]),
                });
            }
            Ok(Some(u.map(|v| v.clamp(-1.0, 1.0))))
        }
        // without slacks, an infeasible QP -- or one the solver cannot finish, which near
        // infeasibility does (tiny gradients of shapes by the shoulder) -- goes to the
        // always-feasible relaxed QP
        SolverStatus::PrimalInfeasible
        | SolverStatus::AlmostPrimalInfeasible
        | SolverStatus::MaxIterations
        | SolverStatus::InsufficientProgress
        | SolverStatus::NumericalError
            if slack.is_none() =>
        {
            Ok(None)
        }
        s => Err(EnvError::SafetyFilter {
            reason: format!(
                "clarabel stopped with status {s:?} after {} iterations",
                sol.iterations
            ),
        }),
    }
}
