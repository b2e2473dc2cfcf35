//! Checks of a gait that do not trust the optimizer (DESIGN §1): from the trajectory alone,
//! with the tolerances of [`Tolerances`], every condition a real robot needs.
//!
//! (a) every collocation segment re-integrated by adaptive Dormand–Prince from its collocated
//! state under the interpolated controls; (b) the generated collision map re-applied to the
//! collocated pre-impact state, the landing foot's approach, the front impulse in the cone, and
//! the rear foot's impulse by momentum balance (m Δv_com − Λ_front, the centre-of-mass velocity
//! by differences) or, for an instantaneous double support, its upward release; (c) the release
//! at lift-off (the rear foot's acceleration); (d) on a fine time grid of the interpolant: the
//! swing foot above the ground, the stance reaction in single support by Newton's law for the
//! whole body, both feet's reactions in double support (the rear one by Newton's law minus the
//! front contact force), knees, joint speeds, the drift of the held foot; (e) the whole-phase
//! open-loop drift — a stability figure, not an error: the optimal gait is open-loop unstable.
//!
//! A failed check names itself, its value and limit, and where it fails, so that the mesh can be
//! refined there (`solve.rs`).

use crate::collision::{in_friction_cone, Impact, Touchdown};
use crate::double_support::{com_velocity, ground_force, DoubleSupport};
use crate::ends::Ends;
use crate::error::Error;
use crate::leg_swap::{apply, inverse_transpose};
use crate::liftoff::Liftoff;
use crate::options::{GaitOptions, KneeConstraint, Tolerances};
use crate::reduced_dynamics::{independent_joints, reduce};
use crate::robot::{Foot, Robot};
use crate::single_support::SingleSupport;
use optimizer::collocation::verification::{check_segments, open_loop_drift};
use optimizer::collocation::{Phase, PhaseTrajectory, Trajectory};

/// Integrator tolerance of the re-integrations.
pub const TOLERANCE: f64 = 1e-10;

/// A check that failed: what, by how much, and where (phase, time of each offending point).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Failure {
    pub check: String,
    pub message: String,
    #[serde(skip)]
    pub at: Vec<(usize, f64)>,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Verification {
    /// Every check passed.
    pub passed: bool,
    pub failures: Vec<Failure>,
    /// Per phase, every segment's one-segment error (relative to 1 + |x|).
    pub segment_errors: Vec<Vec<f64>>,
    /// Largest one-segment error per phase and where.
    pub segment_error: Vec<f64>,
    pub worst_segment: Vec<usize>,
    /// Largest one-segment error of single support outside its first and last segments.
    pub interior_segment_error: f64,
    /// Dormand–Prince steps over all segments.
    pub integrator_steps: usize,
    /// |x⁺ − (q⁻, Δ(q⁻) q̇⁻)|∞: the collision map re-applied to the collocated state.
    pub collision_error: f64,
    /// Swing foot at touch-down minus (L, 0), largest component.
    pub touchdown_position_error: f64,
    /// The landing foot's velocity just before touch-down [m/s].
    pub touchdown_velocity: [f64; 2],
    /// Impulse (Λ_x, Λ_y) on the landing foot [N s] (the collision map re-applied).
    pub impulse: [f64; 2],
    /// On the rear foot [N s], by momentum balance m Δv_com − Λ_front (zero when it leaves).
    pub rear_impulse: [f64; 2],
    /// The rear foot's velocity just after the impact [m/s] (zero when it stays).
    pub rear_liftoff_velocity: [f64; 2],
    /// The released rear foot's vertical acceleration at lift-off [m/s²] (double support).
    pub liftoff_acceleration: f64,
    /// |A x(T) − x(0)|∞ (state and, when imposed, control periodicity).
    pub periodicity_error: f64,
    /// Lowest swing-foot height on the fine grid of single support [m] (its ends are on the
    /// ground), and the height at mid-swing.
    pub min_swing_height: f64,
    pub mid_swing_height: f64,
    /// Lowest normal force of the stance foot in single support [N], largest |F_x| / F_y
    /// (where F_y is above the force floor).
    pub min_stance_normal_force: f64,
    pub max_stance_friction_ratio: f64,
    /// Lowest normal force of each foot (front, rear) on the fine grid of double support [N].
    pub min_normal_force: [f64; 2],
    /// Largest |F_x| / F_y of either foot in double support (must stay ≤ μ), where F_y is
    /// above the force floor (a vanishing force's ratio means nothing).
    pub max_friction_ratio: f64,
    /// Largest distance of the held front foot from (L, 0) in double support [m].
    pub front_foot_drift: f64,
    /// Largest |q̇ᵢ| per joint over the half step [rad/s].
    pub peak_joint_speeds: Vec<f64>,
    /// Whole-phase open-loop re-simulation: final deviation (relative), per phase.
    pub open_loop_drift: Vec<f64>,
    /// Points of the fine grid per phase.
    pub fine_points: usize,
}

/// Collects failures as the checks run.
struct Checks<'a> {
    tol: &'a Tolerances,
    failures: Vec<Failure>,
}

impl Checks<'_> {
    fn fail(&mut self, check: &str, message: String, at: Vec<(usize, f64)>) {
        self.failures.push(Failure {
            check: check.to_string(),
            message,
            at,
        });
    }
    /// [`in_friction_cone`] with the tolerances' slack.
    fn in_cone(&self, f: [f64; 2], mu: f64, floor: f64) -> bool {
        in_friction_cone(f, mu, self.tol.cone, floor)
    }
}

/// Samples of a phase on `fine` intervals: (time, x, u).
fn fine_grid(p: &PhaseTrajectory, fine: usize) -> Vec<(f64, Vec<f64>, Vec<f64>)> {
    (0..=fine)
        .map(|k| {
            let t = p.duration * k as f64 / fine as f64;
            (t, p.state(t), p.control(t))
        })
        .collect()
}

/// Runs every check on the trajectory `traj` (full coordinates; one phase for an instantaneous
/// double support, two otherwise) on a fine grid of `fine` intervals per phase.
pub fn verify(
    robot: &dyn Robot,
    o: &GaitOptions,
    traj: &Trajectory,
    actuated: &[usize],
    fine: usize,
) -> Result<Verification, Error> {
    verify_for(robot, o, traj, actuated, fine, Ends::Periodic)
}

/// [`verify`] for a half step whose ends are tied as `ends` says: periodicity for the gait, the
/// given start and the orbit's end for an off-orbit step.
pub fn verify_for(
    robot: &dyn Robot,
    o: &GaitOptions,
    traj: &Trajectory,
    actuated: &[usize],
    fine: usize,
    ends: Ends,
) -> Result<Verification, Error> {
    let nq = robot.nq();
    let tol = &o.tolerances;
    let mut v = Checks {
        tol,
        failures: Vec::new(),
    };
    let mu = o.friction;
    let weight = robot.total_mass() * robot.gravity();
    let (force_floor, impulse_floor) = (tol.force * weight, tol.force * robot.total_mass());
    let instant = o.instantaneous_double_support();
    let ss = SingleSupport::new(robot, actuated.to_vec(), mu);
    let ds = DoubleSupport::new(robot, actuated.to_vec(), mu);
    let p1 = &traj.phases[0];
    let p2 = traj.phases.get(1);
    let t1 = p1.duration;

    // (a) One-segment errors, and the open-loop drift.
    let mut checks = vec![check_segments(&ss, p1, TOLERANCE)?];
    let mut drift = vec![open_loop_drift(&ss, p1, TOLERANCE)?];
    if let Some(p2) = p2 {
        checks.push(check_segments(&ds, p2, TOLERANCE)?);
        drift.push(open_loop_drift(&ds, p2, TOLERANCE)?);
    }
    for (k, c) in checks.iter().enumerate() {
        let p = &traj.phases[k];
        let bad: Vec<(usize, f64)> = c
            .errors
            .iter()
            .enumerate()
            .filter(|(_, &err)| err > tol.segment_error)
            .map(|(s, _)| (k, 0.5 * (p.mesh[s] + p.mesh[s + 1])))
            .collect();
        if !bad.is_empty() {
            v.fail(
                "one-segment error",
                format!(
                    "{} of {} {} segments re-integrate with an error above {:.0e} (worst {:.2e})",
                    bad.len(),
                    c.errors.len(),
                    ["single-support", "double-support"][k],
                    tol.segment_error,
                    c.max_error
                ),
                bad,
            );
        }
    }

    // (b) The impact, re-applied to the collocated state before it.
    let xm = p1.states.last().unwrap();
    let (qm, qdm) = (&xm[..nq], &xm[nq..]);
    let touchdown = Touchdown::for_gait(robot, o, (0..nq).collect());
    let imp: Impact = touchdown.apply(qm, qdm)?;
    let swap = robot.leg_swap();
    let (xp, q_after, qd_after) = match p2 {
        Some(p2) => (&p2.states[0], qm.to_vec(), imp.qd_plus.clone()),
        None => (&p1.states[0], apply(&swap, qm), apply(&swap, &imp.qd_plus)),
    };
    let collision_error = (0..nq)
        .map(|i| {
            (xp[i] - q_after[i])
                .abs()
                .max((xp[nq + i] - qd_after[i]).abs())
        })
        .fold(0.0, f64::max);
    let foot = robot.foot_position(qm, Foot::Swing);
    let touchdown_position_error = (foot[0] - o.step_length).abs().max(foot[1].abs());
    let at_impact = vec![(0, t1)];
    if collision_error > tol.boundary || touchdown_position_error > tol.boundary {
        v.fail(
            "impact",
            format!(
                "the collision map re-applied differs by {collision_error:.2e}, the foot lands \
                 {touchdown_position_error:.2e} m off (L, 0)"
            ),
            at_impact.clone(),
        );
    }
    let touchdown_velocity = touchdown.foot_velocity(qm, qdm);
    if touchdown_velocity[1] > tol.kinematic - o.min_touchdown_descent {
        v.fail(
            "touch-down approach",
            format!(
                "the landing foot descends at {:.3e} m/s when it reaches the ground (least {})",
                -touchdown_velocity[1], o.min_touchdown_descent
            ),
            at_impact.clone(),
        );
    }
    let speed = touchdown_velocity[0].hypot(touchdown_velocity[1]);
    if speed > o.max_touchdown_speed * (1.0 + tol.limits) {
        v.fail(
            "touch-down speed",
            format!(
                "the landing foot arrives at {speed:.3} m/s (limit {})",
                o.max_touchdown_speed
            ),
            at_impact.clone(),
        );
    }
    if !v.in_cone(imp.front, mu, impulse_floor) {
        v.fail(
            "front impulse",
            format!(
                "the landing foot's impulse ({:.4}, {:.4}) N s is not compressive inside the cone μ = {mu}",
                imp.front[0], imp.front[1]
            ),
            at_impact.clone(),
        );
    }
    let m = robot.total_mass();
    let (mut rear_impulse, mut rear_liftoff_velocity) = ([0.0; 2], [0.0; 2]);
    if instant {
        // The old rear foot is the new swing foot: its velocity at the start of single support.
        rear_liftoff_velocity = touchdown.foot_velocity(&p1.states[0][..nq], &p1.states[0][nq..]);
        if rear_liftoff_velocity[1] < -tol.kinematic {
            v.fail(
                "lift-off at the impact",
                format!(
                    "the rear foot leaves the ground downwards ({:.3e} m/s)",
                    rear_liftoff_velocity[1]
                ),
                vec![(0, 0.0)],
            );
        }
    } else {
        let p2 = p2.unwrap();
        let (before, after) = (
            com_velocity(robot, qm, qdm),
            com_velocity(robot, &p2.states[0][..nq], &p2.states[0][nq..]),
        );
        rear_impulse = [0, 1].map(|k| m * (after[k] - before[k]) - imp.front[k]);
        if !v.in_cone(rear_impulse, mu, impulse_floor)
            || rear_impulse[1] < o.min_rear_impulse - impulse_floor
        {
            v.fail(
                "rear impulse",
                format!(
                    "at touch-down the ground would have to exert ({:.4}, {:.4}) N s on the rear \
                     foot (momentum balance): not compressive inside the cone μ = {mu}, or \
                     below the least normal impulse {} N s",
                    rear_impulse[0], rear_impulse[1], o.min_rear_impulse
                ),
                at_impact.clone(),
            );
        }
    }

    // (c) Lift-off at the end of double support: the released rear foot (the swing foot at the
    // start of single support) must not accelerate into the ground.
    let mut liftoff_acceleration = f64::NAN;
    if !instant {
        let lift = Liftoff {
            robot,
            actuated: actuated.to_vec(),
            phase: 0,
        };
        let x0 = &p1.states[0];
        let (a, _) = lift.foot_acceleration(&x0[..nq], &x0[nq..], &p1.controls[0])?;
        liftoff_acceleration = a[1];
        if a[1] < -tol.kinematic {
            v.fail(
                "lift-off",
                format!(
                    "the released rear foot accelerates into the ground ({:.3e} m/s²)",
                    a[1]
                ),
                vec![(0, 0.0)],
            );
        }
    }

    // Periodicity (states through the leg swap; controls when imposed).
    let last = traj.phases.last().unwrap();
    let mut periodicity_error = 0.0f64;
    if let (Ends::OffOrbit(ends), Some(p2)) = (ends, p2) {
        // The given start, and the orbit's state at the end.
        let xe = reduce(&independent_joints(robot), p2.states.last().unwrap());
        let pairs = [
            (&p1.states[0][..], &ends.start[..]),
            (&xe[..], &ends.end[..]),
        ];
        for (a, b) in pairs {
            for (x, y) in a.iter().zip(b) {
                periodicity_error = periodicity_error.max((x - y).abs());
            }
        }
    } else if let Some(p2) = p2 {
        let (xe, x0) = (p2.states.last().unwrap(), &p1.states[0]);
        let (qe, qde) = (apply(&swap, &xe[..nq]), apply(&swap, &xe[nq..]));
        for i in 0..nq {
            periodicity_error = periodicity_error
                .max((qe[i] - x0[i]).abs())
                .max((qde[i] - x0[nq + i]).abs());
        }
    }
    if o.control_periodicity && matches!(ends, Ends::Periodic) {
        let tau_end = crate::single_support::torques(nq, actuated, last.controls.last().unwrap());
        let tau0 = crate::single_support::torques(nq, actuated, &p1.controls[0]);
        let swapped = apply(&inverse_transpose(&swap, nq), &tau_end);
        for &j in actuated {
            periodicity_error = periodicity_error.max((swapped[j] - tau0[j]).abs());
        }
    }
    if periodicity_error > tol.boundary {
        v.fail(
            "periodicity",
            match ends {
                Ends::Periodic => {
                    format!("the relabelled end differs from the start by {periodicity_error:.2e}")
                }
                Ends::OffOrbit(_) => format!(
                    "the step's start or its end on the orbit is missed by {periodicity_error:.2e}"
                ),
            },
            vec![(0, 0.0)],
        );
    }

    // (d) The fine grid.
    let mut peak_joint_speeds = vec![0.0f64; nq];
    let joint_limits = robot.joint_limits();
    // (worst excess, its joint, where)
    let mut range_violation: (f64, usize, Vec<(usize, f64)>) = (0.0, 0, vec![]);
    let mut speed_violation: Vec<(usize, f64)> = vec![];
    let mut limits = |phase: usize, t: f64, x: &[f64]| {
        for j in 0..nq {
            peak_joint_speeds[j] = peak_joint_speeds[j].max(x[nq + j].abs());
            if x[nq + j].abs() > o.max_joint_speed * (1.0 + tol.limits) {
                speed_violation.push((phase, t));
            }
        }
        if o.knees == KneeConstraint::Human {
            // How far a joint is outside the model's range (the human knees, shoulders …).
            let (joint, worst) = joint_limits
                .iter()
                .enumerate()
                .map(|(j, [l, u])| (j, (l - x[j]).max(x[j] - u)))
                .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
            if worst > tol.limits {
                if worst > range_violation.0 {
                    (range_violation.0, range_violation.1) = (worst, joint);
                }
                range_violation.2.push((phase, t));
            }
        }
    };
    let height = |x: &[f64]| robot.foot_position(&x[..nq], Foot::Swing)[1];
    let mut min_swing_height = f64::INFINITY;
    let mut below = vec![];
    let (mut min_stance, mut stance_ratio) = (f64::INFINITY, 0.0f64);
    let mut stance_bad = vec![];
    let mut xd = vec![0.0; 2 * nq];
    for (t, x, u) in fine_grid(p1, fine) {
        limits(0, t, &x);
        let h = height(&x);
        min_swing_height = min_swing_height.min(h);
        if h < -tol.penetration {
            below.push((0, t));
        }
        ss.dynamics(t, &x, &u, &mut xd)?;
        let f = ground_force(robot, &x[..nq], &x[nq..], &xd[nq..]);
        min_stance = min_stance.min(f[1]);
        if f[1] > force_floor {
            stance_ratio = stance_ratio.max(f[0].abs() / f[1]);
        }
        if !v.in_cone(f, mu, force_floor) {
            stance_bad.push((0, t));
        }
    }
    let mid_swing_height = height(&p1.state(0.5 * t1));
    if !below.is_empty() {
        v.fail(
            "ground clearance",
            format!(
                "the swing foot dips {:.2e} m below the ground (tolerance {:.0e} m) at {} of {} points",
                -min_swing_height,
                tol.penetration,
                below.len(),
                fine + 1
            ),
            below,
        );
    }
    if mid_swing_height < o.clearance - tol.penetration {
        v.fail(
            "mid-swing clearance",
            format!(
                "the swing foot is {mid_swing_height:.4} m high at mid-swing (asked {})",
                o.clearance
            ),
            vec![(0, 0.5 * t1)],
        );
    }
    if !stance_bad.is_empty() {
        v.fail(
            "stance reaction",
            format!(
                "in single support the stance foot's reaction leaves the cone (lowest normal force \
                 {min_stance:.3} N, largest |Fx|/Fy {stance_ratio:.3}, μ = {mu}) at {} points",
                stance_bad.len()
            ),
            stance_bad,
        );
    }
    let mut min_normal_force = [f64::INFINITY; 2];
    let mut max_friction_ratio = 0.0f64;
    let mut front_foot_drift = 0.0f64;
    if let Some(p2) = p2 {
        let mut bad = [vec![], vec![]];
        for (t, x, u) in fine_grid(p2, fine) {
            limits(1, t, &x);
            let (qdd, front) = ds
                .front_contact(&x, &u)
                .map_err(|e| Error::Evaluation(format!("double support at t = {t}: {e}")))?;
            let total = ground_force(robot, &x[..nq], &x[nq..], &qdd);
            let rear = [total[0] - front[0], total[1] - front[1]];
            for (k, f) in [front, rear].into_iter().enumerate() {
                min_normal_force[k] = min_normal_force[k].min(f[1]);
                if f[1] > force_floor {
                    max_friction_ratio = max_friction_ratio.max(f[0].abs() / f[1]);
                }
                let least = if k == 0 { o.min_front_force } else { 0.0 };
                if !v.in_cone(f, mu, force_floor) || f[1] < least - force_floor {
                    bad[k].push((1, t));
                }
            }
            let p = robot.foot_position(&x[..nq], Foot::Swing);
            front_foot_drift = front_foot_drift.max((p[0] - o.step_length).hypot(p[1]));
        }
        for (k, bad) in bad.into_iter().enumerate() {
            if !bad.is_empty() {
                v.fail(
                    ["front reaction", "rear reaction"][k],
                    format!(
                        "in double support the {} foot's reaction leaves the cone (lowest normal \
                         force {:.3} N, largest |Fx|/Fy of both feet {max_friction_ratio:.3}, \
                         μ = {mu}) at {} points",
                        ["front", "rear"][k],
                        min_normal_force[k],
                        bad.len()
                    ),
                    bad,
                );
            }
        }
        if front_foot_drift > tol.foot_drift {
            v.fail(
                "held foot",
                format!("the front foot drifts {front_foot_drift:.2e} m from (L, 0)"),
                vec![(1, 0.5 * p2.duration)],
            );
        }
    }
    if !range_violation.2.is_empty() {
        v.fail(
            "joint ranges",
            format!(
                "joints leave the model's range at {} points, by up to {:.3e} ({})",
                range_violation.2.len(),
                range_violation.0,
                robot.joint_names()[range_violation.1]
            ),
            range_violation.2,
        );
    }
    if !speed_violation.is_empty() {
        v.fail(
            "joint speed",
            format!(
                "a joint turns faster than {} rad/s (peak {:.2})",
                o.max_joint_speed,
                peak_joint_speeds.iter().fold(0.0f64, |a, b| a.max(*b))
            ),
            speed_violation,
        );
    }
    let s1 = &checks[0].errors;
    Ok(Verification {
        passed: v.failures.is_empty(),
        failures: v.failures,
        segment_error: checks.iter().map(|c| c.max_error).collect(),
        worst_segment: checks.iter().map(|c| argmax(&c.errors)).collect(),
        interior_segment_error: s1[1..s1.len() - 1].iter().fold(0.0, |m, v| m.max(*v)),
        integrator_steps: checks.iter().map(|c| c.steps).sum(),
        segment_errors: checks.into_iter().map(|c| c.errors).collect(),
        collision_error,
        touchdown_position_error,
        touchdown_velocity,
        impulse: imp.front,
        rear_impulse,
        rear_liftoff_velocity,
        liftoff_acceleration,
        periodicity_error,
        min_swing_height,
        mid_swing_height,
        min_stance_normal_force: min_stance,
        max_stance_friction_ratio: stance_ratio,
        min_normal_force,
        max_friction_ratio,
        front_foot_drift,
        peak_joint_speeds,
        open_loop_drift: drift,
        fine_points: fine + 1,
    })
}

fn argmax(v: &[f64]) -> usize {
    (0..v.len()).fold(0, |b, i| if v[i] > v[b] { i } else { b })
}

impl Verification {
    /// One line naming every failed check.
    pub fn summary(&self) -> String {
        if self.passed {
            "passes every check".into()
        } else {
            self.failures
                .iter()
                .map(|f| format!("{}: {}", f.check, f.message))
                .collect::<Vec<_>>()
                .join("; ")
        }
    }

    /// The report `biped walk` prints.
    pub fn print(&self, o: &GaitOptions, joint_names: &[String]) {
        let tol = &o.tolerances;
        let mu = o.friction;
        println!("Verification (independent of the optimizer)");
        let ds = self.segment_error.len() > 1;
        println!(
            "  one-segment error, Dormand–Prince tol {TOLERANCE:.0e} .. SS {:.2e} (segment {}){}; {} steps (limit {:.0e})",
            self.segment_error[0],
            self.worst_segment[0],
            if ds {
                format!(", DS {:.2e} (segment {})", self.segment_error[1], self.worst_segment[1])
            } else {
                String::new()
            },
            self.integrator_steps,
            tol.segment_error
        );
        println!(
            "  one-segment error, SS interior segments .. {:.2e}",
            self.interior_segment_error
        );
        println!(
            "  collision map re-applied ........ {:.2e}; touch-down position error {:.2e} m",
            self.collision_error, self.touchdown_position_error
        );
        println!(
            "  touch-down foot velocity ........ ({:.4}, {:.4}) m/s, speed {:.4} m/s",
            self.touchdown_velocity[0],
            self.touchdown_velocity[1],
            self.touchdown_velocity[0].hypot(self.touchdown_velocity[1])
        );
        println!(
            "  impulse front (Λx, Λy) .......... ({:.4}, {:.4}) N s",
            self.impulse[0], self.impulse[1]
        );
        if ds {
            println!(
                "  impulse rear, momentum balance .. ({:.4}, {:.4}) N s",
                self.rear_impulse[0], self.rear_impulse[1]
            );
            println!(
                "  lift-off: released rear foot .... a_y = {:.4} m/s²",
                self.liftoff_acceleration
            );
        } else {
            println!(
                "  rear foot leaves at ............. ({:.4}, {:.4}) m/s",
                self.rear_liftoff_velocity[0], self.rear_liftoff_velocity[1]
            );
        }
        println!(
            "  periodicity |A x(T) − x(0)| ..... {:.2e}",
            self.periodicity_error
        );
        println!(
            "  swing foot, {} points .......... lowest {:.2e} m, mid-swing {:.4} m",
            self.fine_points, self.min_swing_height, self.mid_swing_height
        );
        println!(
            "  stance reaction in SS ........... F_y ≥ {:.3} N; max |Fx|/Fy {:.3} (μ = {mu})",
            self.min_stance_normal_force, self.max_stance_friction_ratio
        );
        if ds {
            println!(
                "  normal forces in DS ............. front ≥ {:.3} N, rear ≥ {:.3} N; max |Fx|/Fy {:.3} (μ = {mu})",
                self.min_normal_force[0], self.min_normal_force[1], self.max_friction_ratio
            );
            println!(
                "  front-foot drift in DS .......... {:.2e} m",
                self.front_foot_drift
            );
        }
        let speeds: Vec<String> = joint_names
            .iter()
            .zip(&self.peak_joint_speeds)
            .map(|(n, s)| format!("{n} {s:.2}"))
            .collect();
        println!("  peak joint speeds [rad/s] ....... {}", speeds.join(", "));
        let drift: Vec<String> = self
            .open_loop_drift
            .iter()
            .map(|d| format!("{d:.2e}"))
            .collect();
        println!(
            "  open-loop drift (stability, not error): {}",
            drift.join(", ")
        );
        if self.passed {
            println!("  verdict ......................... passes every check");
        } else {
            println!("  verdict ......................... FAILS:");
            for f in &self.failures {
                println!("    - {}: {}", f.check, f.message);
            }
        }
    }
}
