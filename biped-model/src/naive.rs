//! A naively chosen walking trajectory (the paper's comparison, §5) and the solver's first
//! start: key poses — start (swing foot on the ground behind), mid-swing (stance leg upright,
//! swing foot lifted), collision (swing foot on the ground ahead), end of double support (the
//! start pose relabelled) — joined by cubic Hermite curves in joint space; double support is
//! projected onto the contact manifold (front foot held at the step length); the velocities
//! obey the same boundary conditions as the optimum (swing foot at rest at lift-off, the impact
//! map at touch-down, leg-swap periodicity), and the torques come from inverse dynamics with
//! the same contact model. In double support the robot is over-actuated: the torques are the
//! least-norm ones that, with some front-foot force, produce the motion.

use crate::error::Error;
use crate::options::{actuated_joints, GaitOptions, KneeConstraint};
use crate::robot::{Foot, Robot};
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

/// Samples of one phase on a uniform time grid: states x = (q, q̇) and all joint torques τ.
#[derive(Debug, Clone)]
pub struct PhaseSamples {
    pub duration: f64,
    pub states: Vec<Vec<f64>>,
    pub torques: Vec<Vec<f64>>,
}

impl PhaseSamples {
    /// (x, τ) at normalised time s ∈ [0, 1], linear between samples.
    pub fn at(&self, s: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.states.len() - 1;
        let p = (s.clamp(0.0, 1.0) * n as f64).min(n as f64 - 1e-12);
        let (k, w) = (p.floor() as usize, p - p.floor());
        let lerp = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x + w * (y - x)).collect();
        (
            lerp(&self.states[k], &self.states[k + 1]),
            lerp(&self.torques[k], &self.torques[k + 1]),
        )
    }

    /// ∫ Σ_{j ∈ joints} τ_j² dt by the trapezoidal rule on the samples.
    pub fn cost(&self, joints: &[usize]) -> f64 {
        let h = self.duration / (self.torques.len() - 1) as f64;
        let l: Vec<f64> = self
            .torques
            .iter()
            .map(|t| joints.iter().map(|&j| t[j] * t[j]).sum())
            .collect();
        h * (l.iter().sum::<f64>() - 0.5 * (l[0] + l[l.len() - 1]))
    }
}

/// Joint positions or velocities at the samples of a phase.
type Poses = Vec<Vec<f64>>;

#[derive(Debug, Clone)]
pub struct NaiveGait {
    pub single_support: Arc<PhaseSamples>,
    pub double_support: Arc<PhaseSamples>,
}

/// The task coordinates of a pose: hip position, torso angle and swing-foot position, from
/// the five joints of the leg chain (ankle, knee, hip, hip, knee), and every other joint (arms,
/// an upper body) held at rest: one task coordinate per joint.
struct Task {
    chain: [usize; 5],
    /// Joints off the chain and the angle each is held at.
    held: Vec<(usize, f64)>,
}

impl Task {
    fn new(robot: &dyn Robot) -> Result<Self, Error> {
        let chain: [usize; 5] = robot.leg_chain().try_into().map_err(|c: Vec<usize>| {
            Error::Robot(format!(
                "naive gait: the legs need an ankle, a knee and a hip each (the chain from \
                     the stance foot to the swing foot has {} joints, not 5)",
                c.len()
            ))
        })?;
        let limits = robot.joint_limits();
        let held = (0..robot.nq())
            .filter(|j| !chain.contains(j))
            .map(|j| (j, 0.0f64.clamp(limits[j][0], limits[j][1])))
            .collect();
        Ok(Self { chain, held })
    }

    /// (hip x, hip y, torso absolute angle, swing foot x, swing foot y, the held joints).
    fn eval(&self, robot: &dyn Robot, q: &[f64]) -> Vec<f64> {
        let hip = robot.joint_position(q, self.chain[2]);
        let foot = robot.foot_position(q, Foot::Swing);
        let torso: f64 = self.chain[..3].iter().map(|&j| q[j]).sum();
        let mut f = vec![hip[0], hip[1], torso, foot[0], foot[1]];
        f.extend(self.held.iter().map(|&(j, _)| q[j]));
        f
    }

    /// The task's target from the five chain coordinates and their rates (held joints at rest).
    fn target(&self, chain: [f64; 5], rates: [f64; 5]) -> (Vec<f64>, Vec<f64>) {
        let mut x = chain.to_vec();
        x.extend(self.held.iter().map(|&(_, v)| v));
        let mut xd = rates.to_vec();
        xd.extend(self.held.iter().map(|_| 0.0));
        (x, xd)
    }

    /// Forward-difference task Jacobian.
    fn jacobian(&self, robot: &dyn Robot, q: &[f64]) -> DMatrix<f64> {
        let n = q.len();
        let f0 = self.eval(robot, q);
        let mut j = DMatrix::zeros(n, n);
        for k in 0..n {
            let mut qp = q.to_vec();
            let h = 1e-7;
            qp[k] += h;
            let f = self.eval(robot, &qp);
            for i in 0..n {
                j[(i, k)] = (f[i] - f0[i]) / h;
            }
        }
        j
    }

    /// Newton's method on the task from `q`.
    fn inverse_kinematics(
        &self,
        robot: &dyn Robot,
        mut q: Vec<f64>,
        target: &[f64],
    ) -> Result<Vec<f64>, Error> {
        let n = q.len();
        let residual = |q: &[f64]| -> Vec<f64> {
            self.eval(robot, q)
                .iter()
                .zip(target)
                .map(|(f, t)| f - t)
                .collect()
        };
        for _ in 0..50 {
            let r = residual(&q);
            if r.iter().all(|v| v.abs() < 1e-12) {
                return Ok(q);
            }
            let dq = self
                .jacobian(robot, &q)
                .lu()
                .solve(&DVector::from_vec(r))
                .ok_or_else(|| Error::Robot("naive gait: singular pose (legs straight?)".into()))?;
            for k in 0..n {
                q[k] -= dq[k];
            }
        }
        if residual(&q).iter().all(|v| v.abs() < 1e-9) {
            Ok(q)
        } else {
            Err(Error::Robot(format!(
                "naive gait: no pose reaches hip ({:.3}, {:.3}) and foot ({:.3}, {:.3})",
                target[0], target[1], target[3], target[4]
            )))
        }
    }
}

/// The shape of a naive gait: how far the legs are extended at the widest stance, how the
/// torso leans, how high the swing foot lifts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NaiveShape {
    /// Hip–foot distance at the widest stance over the leg length.
    pub extension: f64,
    /// Absolute torso angle [rad] (counter-clockwise positive: negative leans forward).
    pub lean: f64,
    /// Mid-swing foot height over the leg length (at least the options' clearance).
    pub lift: f64,
}

impl Default for NaiveShape {
    fn default() -> Self {
        Self {
            extension: 0.97,
            lean: 0.0,
            lift: 0.05,
        }
    }
}

impl std::fmt::Display for NaiveShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "legs {:.0} % extended, torso {:+.2} rad, lift {:.0} % leg",
            100.0 * self.extension,
            self.lean,
            100.0 * self.lift
        )
    }
}

/// The naive gait of the default shape.
pub fn naive_gait(robot: &dyn Robot, o: &GaitOptions, samples: usize) -> Result<NaiveGait, Error> {
    naive_gait_shaped(robot, o, NaiveShape::default(), samples)
}

/// The naive gait for the given options and shape; `samples` intervals per phase. Any robot
/// whose legs have an ankle, a knee and a hip ([`Task`]).
///
/// The hip moves at the mean speed L/T at a constant height (legs `extension` extended at the
/// widest stance), the torso keeps its `lean`, the swing foot follows a cycloid-like arc from
/// (−L, 0) to (L, 0) with zero velocity at both ends and its lift at mid-swing; in double
/// support both feet stay put. So the boundary conditions hold by construction: the swing foot
/// lands at rest (no impulse), and the end of double support, relabelled, is the start of
/// single support.
pub fn naive_gait_shaped(
    robot: &dyn Robot,
    o: &GaitOptions,
    shape: NaiveShape,
    samples: usize,
) -> Result<NaiveGait, Error> {
    let nq = robot.nq();
    let task = Task::new(robot)?;
    let (l, t) = (o.step_length, o.duration);
    let [t1, t2] = o.phase_durations();
    let v = l / t;
    let a = 0.5 * v * t1; // hip behind the stance foot at lift-off, ahead of it at touch-down
    let widest = a.max(l - a);
    let reach = shape.extension * robot.leg_length();
    if widest >= reach {
        return Err(Error::Robot(format!(
            "naive gait: the legs ({:.3} m) cannot span {widest:.3} m",
            robot.leg_length()
        )));
    }
    let height = (reach * reach - widest * widest).sqrt();
    let clearance = o.clearance.max(shape.lift * robot.leg_length());
    let two_pi = 2.0 * std::f64::consts::PI;
    // Targets and their rates at time t of each phase.
    let ss_target = |t: f64| -> (Vec<f64>, Vec<f64>) {
        let s = t / t1;
        let x = -l + 2.0 * l * (s - (two_pi * s).sin() / two_pi);
        let xd = 2.0 * l * (1.0 - (two_pi * s).cos()) / t1;
        let y = 0.5 * clearance * (1.0 - (two_pi * s).cos());
        let yd = 0.5 * clearance * two_pi * (two_pi * s).sin() / t1;
        task.target(
            [-a + v * t, height, shape.lean, x, y],
            [v, 0.0, 0.0, xd, yd],
        )
    };
    let ds_target = |t: f64| -> (Vec<f64>, Vec<f64>) {
        task.target(
            [a + v * t, height, shape.lean, l, 0.0],
            [v, 0.0, 0.0, 0.0, 0.0],
        )
    };
    let phase = |duration: f64,
                 target: &dyn Fn(f64) -> (Vec<f64>, Vec<f64>),
                 mut q: Vec<f64>|
     -> Result<(Poses, Poses), Error> {
        let (mut qs, mut qds) = (vec![], vec![]);
        for k in 0..=samples {
            let (x, xd) = target(duration * k as f64 / samples as f64);
            q = task.inverse_kinematics(robot, q, &x)?;
            let qd = task
                .jacobian(robot, &q)
                .lu()
                .solve(&DVector::from_row_slice(&xd))
                .ok_or_else(|| Error::Robot("naive gait: singular pose".into()))?;
            qs.push(q.clone());
            qds.push(qd.iter().copied().collect());
        }
        Ok((qs, qds))
    };
    // Knees bent (stance knee forward, swing knee back), every other joint at rest.
    let mut bent = vec![0.0; nq];
    for (&j, v) in task.chain.iter().zip([0.1, 0.3, -0.4, 0.3, -0.4]) {
        bent[j] = v;
    }
    for &(j, v) in &task.held {
        bent[j] = v;
    }
    let (q1, qd1) = phase(t1, &ss_target, bent.clone())?;
    // An instantaneous double support has no phase: its samples are the touch-down pose.
    let (q2, qd2) = if t2 > 0.0 {
        phase(t2, &ds_target, q1[samples].clone())?
    } else {
        (
            vec![q1[samples].clone(); samples + 1],
            vec![vec![0.0; nq]; samples + 1],
        )
    };
    let limits = robot.joint_limits();
    let outside = |q: &Vec<f64>| {
        q.iter()
            .zip(&limits)
            .any(|(v, [l, u])| *v < l - 1e-9 || *v > u + 1e-9)
    };
    if o.knees == KneeConstraint::Human && q1.iter().chain(&q2).any(outside) {
        return Err(Error::Robot(
            "naive gait: a joint (the knees) would leave the model's range".into(),
        ));
    }
    let actuated = actuated_joints(robot, o);
    let h1 = t1 / samples as f64;
    let h2 = t2 / samples as f64;
    let build =
        |qs: &[Vec<f64>], qds: &[Vec<f64>], h: f64, duration: f64, double: bool| -> PhaseSamples {
            let mut out = PhaseSamples {
                duration,
                states: vec![],
                torques: vec![],
            };
            for k in 0..=samples {
                let (i, j, w) = match k {
                    0 => (0, 1, h),
                    k if k == samples => (k - 1, k, h),
                    k => (k - 1, k + 1, 2.0 * h),
                };
                let qdd: Vec<f64> = (0..nq)
                    .map(|r| {
                        if w > 0.0 {
                            (qds[j][r] - qds[i][r]) / w
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let tau = if double && duration == 0.0 {
                    vec![0.0; nq]
                } else if double {
                    double_support_torques(robot, &qs[k], &qds[k], &qdd, &actuated)
                } else {
                    robot.inverse_dynamics(&qs[k], &qds[k], &qdd)
                };
                out.states
                    .push(qs[k].iter().chain(&qds[k]).copied().collect());
                out.torques.push(tau);
            }
            out
        };
    Ok(NaiveGait {
        single_support: Arc::new(build(&q1, &qd1, h1, t1, false)),
        double_support: Arc::new(build(&q2, &qd2, h2, t2, true)),
    })
}

/// Least-norm actuated torques u with Sᵀu + Jᵀλ = M q̈ + h(q, q̇) for some front-foot force λ:
/// u = (P Sᵀ)⁺ P r with P the projector that annihilates Jᵀλ.
fn double_support_torques(
    robot: &dyn Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    actuated: &[usize],
) -> Vec<f64> {
    let nq = q.len();
    let r = DVector::from_vec(robot.inverse_dynamics(q, qd, qdd));
    let j = DMatrix::from_row_slice(2, nq, &robot.foot_jacobian(q, Foot::Swing));
    let jt = j.transpose();
    let p = match (&j * &jt).try_inverse() {
        Some(inv) => DMatrix::identity(nq, nq) - &jt * inv * &j,
        None => DMatrix::identity(nq, nq),
    };
    let st = DMatrix::from_fn(
        nq,
        actuated.len(),
        |i, k| if actuated[k] == i { 1.0 } else { 0.0 },
    );
    let a = &p * st;
    let u = a
        .svd(true, true)
        .solve(&(&p * r), 1e-12)
        .unwrap_or_else(|_| DVector::zeros(actuated.len()));
    let mut tau = vec![0.0; nq];
    for (k, &i) in actuated.iter().enumerate() {
        tau[i] = u[k];
    }
    tau
}
