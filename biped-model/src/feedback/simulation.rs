//! Many steps of the hybrid walking system under a feedback law: the plant that the law
//! controls, which may differ from the model it was built on (a heavier torso, a longer shin).
//!
//! Per controller tick the control is held and the phase's dynamics integrated by adaptive
//! Dormand–Prince (single support: ABA with the stance foot pinned; double support: the contact
//! algorithm with both feet held). Touch-down is the swing foot's height reaching zero after it
//! has risen, located by bisection within the tick; the impact map (paper eq. 6) follows, both
//! feet's impulses checked (a rear impulse that would pull releases the rear foot instead). The
//! rear foot leaves the ground when the law's next control accelerates it upwards, at the end of
//! the orbit's double-support time or later; or by itself, when its normal force vanishes.
//!
//! The robot falls when a condition a real robot needs fails: a foot's reaction leaves its
//! friction cone (or would pull), the body touches the ground, the swing foot scuffs behind the
//! stance foot, no touch-down comes, or the rear foot cannot leave.

use super::{Clock, FeedbackLaw, LawContext};
use crate::collision::{in_friction_cone, Touchdown};
use crate::double_support::{ground_force, DoubleSupport};
use crate::error::Error;
use crate::leg_swap::relabel_state;
use crate::liftoff::Liftoff;
use crate::off_orbit::{Orbit, Section};
use crate::options::GaitOptions;
use crate::robot::{Foot, Robot};
use crate::single_support::SingleSupport;
use nalgebra::{DMatrix, DVector};
use optimizer::collocation::Phase;
use optimizer::dormand_prince::integrate;

/// A horizontal impulse on the body at its centre of mass, during single support.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Push {
    /// The step (from 0) it happens in.
    pub step: usize,
    /// When, as a fraction of single support.
    pub phase: f64,
    /// [N s], positive forwards.
    pub impulse: f64,
}

#[derive(Debug, Clone)]
pub struct SimOptions {
    pub steps: usize,
    /// Section coordinates of the lift-off the first step starts from.
    pub start: Vec<f64>,
    pub push: Option<Push>,
    /// Integrator tolerance.
    pub tolerance: f64,
    /// Keep every tick's state and control (for plots).
    pub record: bool,
}

/// One completed step.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct StepRecord {
    pub single_support: f64,
    pub double_support: f64,
    /// ∫‖u‖² dt over the step.
    pub cost: f64,
    /// Where the swing foot landed, ahead of the stance foot [m].
    pub step_length: f64,
    /// Section coordinates at the lift-off ending the step.
    pub z_end: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Outcome {
    Walked,
    Fell {
        step: usize,
        time: f64,
        reason: String,
    },
}

/// A tick's record: time since the start, step, phase, full state (stance foot at the origin)
/// and the held control.
#[derive(Debug, Clone)]
pub struct Sample {
    pub t: f64,
    pub step: usize,
    pub phase: usize,
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    /// The stance foot's position in the world [m].
    pub origin: f64,
}

#[derive(Debug, Clone)]
pub struct SimResult {
    pub steps: Vec<StepRecord>,
    pub outcome: Outcome,
    pub samples: Vec<Sample>,
}

impl SimResult {
    pub fn fell(&self) -> bool {
        self.outcome != Outcome::Walked
    }
}

struct Plant<'a> {
    robot: &'a dyn Robot,
    ss: SingleSupport<'a>,
    ds: DoubleSupport<'a>,
    section: Section<'a>,
    touchdown: Touchdown<'a>,
    release: Touchdown<'a>,
    liftoff: Liftoff<'a>,
    mu: f64,
    /// Relative slack of the cones (the verification's).
    cone: f64,
    force_floor: f64,
    impulse_floor: f64,
    tol: f64,
}

impl Plant<'_> {
    fn nq(&self) -> usize {
        self.robot.nq()
    }

    fn flow(&self, phase: usize, x: &[f64], u: &[f64], h: f64) -> Result<Vec<f64>, Error> {
        let p: &dyn Phase = if phase == 0 { &self.ss } else { &self.ds };
        let mut f = |t: f64, x: &[f64], xd: &mut [f64]| p.dynamics(t, x, u, xd);
        integrate(&mut f, 0.0, h, x, self.tol)
            .map(|r| r.0)
            .map_err(|e| Error::Feedback(format!("integration failed: {e}")))
    }

    fn swing_height(&self, x: &[f64]) -> f64 {
        self.robot.foot_position(&x[..self.nq()], Foot::Swing)[1]
    }

    fn in_cone(&self, f: [f64; 2], floor: f64) -> bool {
        in_friction_cone(f, self.mu, self.cone, floor)
    }

    /// The body (every skeleton point but the feet) above the ground.
    fn body_down(&self, x: &[f64]) -> Option<String> {
        let q = &x[..self.nq()];
        let feet = [Foot::Stance, Foot::Swing].map(|f| self.robot.foot_position(q, f));
        let is_foot = |p: &[f64; 2]| {
            feet.iter()
                .any(|f| (f[0] - p[0]).abs() < 1e-9 && (f[1] - p[1]).abs() < 1e-9)
        };
        for (l, line) in self.robot.skeleton(q).iter().enumerate() {
            for p in line {
                if !is_foot(p) && p[1] < 0.0 {
                    return Some(format!(
                        "the body touches the ground ({} at ({:.3}, {:.3}) m)",
                        self.robot.skeleton_links()[l],
                        p[0],
                        p[1]
                    ));
                }
            }
        }
        None
    }

    /// Single support over one tick: the state after it, and the time into it of the
    /// touch-down if it happens within it (located by bisection). Err: the robot falls.
    fn single_support_tick(
        &self,
        x: &[f64],
        u: &[f64],
        h: f64,
        armed: bool,
    ) -> Result<(Vec<f64>, Option<f64>), String> {
        let f = self.ss.stance_reaction(x, u).map_err(|e| e.to_string())?;
        if !self.in_cone(f, self.force_floor) {
            return Err(format!(
                "the stance foot's reaction ({:.1}, {:.1}) N leaves the friction cone",
                f[0], f[1]
            ));
        }
        let next = self.flow(0, x, u, h)?;
        if armed && self.swing_height(&next) <= 0.0 {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if self.swing_height(&self.flow(0, x, u, mid)?) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Ok((self.flow(0, x, u, hi)?, Some(hi)));
        }
        match self.body_down(&next) {
            Some(why) => Err(why),
            None => Ok((next, None)),
        }
    }

    /// Both feet's reactions in double support: (front, rear).
    fn reactions(&self, x: &[f64], u: &[f64]) -> Result<([f64; 2], [f64; 2]), Error> {
        let nq = self.nq();
        let (qdd, front) = self
            .ds
            .front_contact(x, u)
            .map_err(|e| Error::Feedback(e.to_string()))?;
        let total = ground_force(self.robot, &x[..nq], &x[nq..], &qdd);
        Ok((front, [total[0] - front[0], total[1] - front[1]]))
    }

    /// The push's velocity change: Δq̇ = M⁻¹ J_comᵀ (P, 0).
    fn push(&self, x: &[f64], impulse: f64) -> Vec<f64> {
        let nq = self.nq();
        let q = &x[..nq];
        let zero = vec![0.0; nq];
        let bias = self.robot.inverse_dynamics(q, &zero, &zero);
        let mut m = DMatrix::zeros(nq, nq);
        let mut jt = DVector::zeros(nq);
        for j in 0..nq {
            let mut e = zero.clone();
            e[j] = 1.0;
            let col = self.robot.inverse_dynamics(q, &zero, &e);
            for i in 0..nq {
                m[(i, j)] = col[i] - bias[i];
            }
            let h = 1e-6;
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[j] += h;
            qm[j] -= h;
            let d = self.robot.center_of_mass(&qp)[0] - self.robot.center_of_mass(&qm)[0];
            jt[j] = d / (2.0 * h) * impulse;
        }
        let dqd = m
            .cholesky()
            .map(|c| c.solve(&jt))
            .unwrap_or(DVector::zeros(nq));
        let mut out = x.to_vec();
        for i in 0..nq {
            out[nq + i] += dqd[i];
        }
        out
    }
}

/// The walk in progress: the state (stance foot at the origin), the section coordinates of
/// the last lift-off, the time, and where the stance foot stands.
struct Walk<'a> {
    p: Plant<'a>,
    law: &'a dyn FeedbackLaw,
    clock: &'a Clock,
    sim: &'a SimOptions,
    kinematic: f64,
    x: Vec<f64>,
    z: Vec<f64>,
    t: f64,
    origin: f64,
    samples: Vec<Sample>,
}

impl Walk<'_> {
    fn control(&self, phase: usize, tick: usize) -> Vec<f64> {
        let ctx = LawContext {
            phase,
            tick,
            z_step: &self.z,
        };
        self.law.control(&ctx, &self.x)
    }

    fn record(&mut self, step: usize, phase: usize, u: &[f64]) {
        if self.sim.record {
            self.samples.push(Sample {
                t: self.t,
                step,
                phase,
                x: self.x.clone(),
                u: u.to_vec(),
                origin: self.origin,
            });
        }
    }

    /// Single support until touch-down: its duration, the step length and ∫‖u‖² dt.
    fn single_support(&mut self, step: usize) -> Result<(f64, f64, f64), Error> {
        let (clock, nq) = (self.clock, self.p.nq());
        let push = self.sim.push.filter(|push| push.step == step);
        let push_tick = push.map(|push| (push.phase * clock.ticks[0] as f64).round() as usize);
        let (h, mut cost, mut armed) = (clock.dt[0], 0.0, false);
        for tick in 0..=2 * clock.ticks[0] {
            if Some(tick) == push_tick {
                self.x = self.p.push(&self.x, push.unwrap().impulse);
            }
            let u = self.control(0, tick);
            self.record(step, 0, &u);
            let (next, touchdown) = self
                .p
                .single_support_tick(&self.x, &u, h, armed)
                .map_err(Error::Feedback)?;
            self.x = next;
            armed = armed || self.p.swing_height(&self.x) > 1e-3;
            let dt = touchdown.unwrap_or(h);
            cost += u_sq(&u) * dt;
            self.t += dt;
            if touchdown.is_some() {
                let length = self.p.robot.foot_position(&self.x[..nq], Foot::Swing)[0];
                return Ok((tick as f64 * h + dt, length, cost));
            }
        }
        Err(Error::Feedback(
            "the swing foot never reaches the ground".into(),
        ))
    }

    /// The touch-down's impact (paper eq. 6) on the state; whether double support follows
    /// (the rear foot held) or the rear foot left with the impact.
    fn impact(&mut self) -> Result<bool, Error> {
        let (p, nq) = (&self.p, self.p.nq());
        let (q, qd) = (&self.x[..nq], &self.x[nq..]);
        let imp = p
            .touchdown
            .apply(q, qd)
            .map_err(|e| Error::Feedback(e.to_string()))?;
        if !p.in_cone(imp.front, p.impulse_floor) {
            return Err(Error::Feedback(format!(
                "the landing foot's impulse ({:.3}, {:.3}) N s leaves the friction cone",
                imp.front[0], imp.front[1]
            )));
        }
        if imp.rear[1] < -p.impulse_floor {
            // The ground cannot pull the rear foot down: it leaves with the impact.
            let free = p
                .release
                .apply(q, qd)
                .map_err(|e| Error::Feedback(e.to_string()))?;
            if free.rear_velocity[1] < 0.0 || !p.in_cone(free.front, p.impulse_floor) {
                return Err(Error::Feedback(
                    "the impact drives the rear foot into the ground".into(),
                ));
            }
            self.x[nq..].copy_from_slice(&free.qd_plus);
            return Ok(false);
        }
        if !p.in_cone(imp.rear, p.impulse_floor) {
            return Err(Error::Feedback(format!(
                "the rear foot's impulse ({:.3}, {:.3}) N s leaves the friction cone",
                imp.rear[0], imp.rear[1]
            )));
        }
        self.x[nq..].copy_from_slice(&imp.qd_plus);
        Ok(true)
    }

    /// Double support until the rear foot can leave: its duration and ∫‖u‖² dt.
    fn double_support(&mut self, step: usize) -> Result<(f64, f64), Error> {
        let (clock, nq) = (self.clock, self.p.nq());
        let weight = self.p.robot.total_mass() * self.p.robot.gravity();
        let (h, mut cost, mut duration) = (clock.dt[1], 0.0, 0.0);
        let limit = clock.ticks[1] + clock.ticks[1] / 2 + 1;
        for tick in 0.. {
            let u = self.control(1, tick);
            let p = &self.p;
            let (front, rear) = p.reactions(&self.x, &u)?;
            if !p.in_cone(front, p.force_floor) {
                return Err(Error::Feedback(format!(
                    "in double support the front foot's reaction ({:.1}, {:.1}) N leaves the cone",
                    front[0], front[1]
                )));
            }
            // A rear foot unloaded below 1 % of body weight is leaving (its last newtons may
            // not hold friction: it lifts rather than slides).
            let rear_leaves = rear[1] <= 0.01 * weight;
            if !rear_leaves && !p.in_cone(rear, p.force_floor) {
                return Err(Error::Feedback(format!(
                    "in double support the rear foot's reaction ({:.1}, {:.1}) N leaves the cone",
                    rear[0], rear[1]
                )));
            }
            if tick >= clock.ticks[1] || rear_leaves {
                let zn = p.section.coordinates(&self.x);
                let xn = relabel_state(&p.robot.leg_swap(), &self.x);
                let ctx = LawContext {
                    phase: 0,
                    tick: 0,
                    z_step: &zn,
                };
                let un = self.law.control(&ctx, &xn);
                let up = p
                    .liftoff
                    .foot_acceleration(&xn[..nq], &xn[nq..], &un)
                    .is_ok_and(|(a, _)| a[1] >= -self.kinematic);
                if up || rear_leaves {
                    break;
                }
                if tick >= limit {
                    return Err(Error::Feedback(
                        "the rear foot cannot leave the ground".into(),
                    ));
                }
            }
            self.record(step, 1, &u);
            self.x = self.p.flow(1, &self.x, &u, h)?;
            if let Some(why) = self.p.body_down(&self.x) {
                return Err(Error::Feedback(why));
            }
            cost += u_sq(&u) * h;
            self.t += h;
            duration += h;
        }
        Ok((duration, cost))
    }

    /// One step, from lift-off to lift-off; the legs relabelled at its end.
    fn step(&mut self, step: usize) -> Result<StepRecord, Error> {
        let (single_support, step_length, mut cost) = self.single_support(step)?;
        if step_length <= 0.0 {
            return Err(Error::Feedback(format!(
                "the swing foot scuffs the ground {:.3} m behind the stance foot",
                -step_length
            )));
        }
        let mut double_support = 0.0;
        if self.impact()? {
            let (d, c) = self.double_support(step)?;
            double_support = d;
            cost += c;
        }
        self.z = self.p.section.coordinates(&self.x);
        self.x = relabel_state(&self.p.robot.leg_swap(), &self.x);
        self.origin += step_length;
        Ok(StepRecord {
            single_support,
            double_support,
            cost,
            step_length,
            z_end: self.z.clone(),
        })
    }
}

fn u_sq(u: &[f64]) -> f64 {
    u.iter().map(|v| v * v).sum()
}

/// Simulates `sim.steps` steps of `plant` under `law` (the gait options give friction and the
/// contact tolerances).
pub fn simulate(
    plant: &dyn Robot,
    o: &GaitOptions,
    orbit: &Orbit,
    clock: &Clock,
    law: &dyn FeedbackLaw,
    sim: &SimOptions,
) -> SimResult {
    let fell = |time: f64, reason: String| SimResult {
        steps: vec![],
        outcome: Outcome::Fell {
            step: 0,
            time,
            reason,
        },
        samples: vec![],
    };
    let nx = orbit.trajectory.phases[0].states[0].len();
    if nx != 2 * plant.nq() {
        return fell(
            0.0,
            format!(
                "the plant has {} joints, the law's model {}",
                plant.nq(),
                nx / 2
            ),
        );
    }
    let all_joints: Vec<usize> = (0..plant.nq()).collect();
    let weight = plant.total_mass() * plant.gravity();
    let p = Plant {
        robot: plant,
        ss: SingleSupport::new(plant, orbit.actuated.clone(), o.friction),
        ds: DoubleSupport::new(plant, orbit.actuated.clone(), o.friction),
        section: Section::new(plant, o),
        touchdown: Touchdown::for_gait(plant, o, all_joints.clone()),
        release: Touchdown {
            rear_held: false,
            ..Touchdown::for_gait(plant, o, all_joints)
        },
        liftoff: Liftoff {
            robot: plant,
            actuated: orbit.actuated.clone(),
            phase: 0,
        },
        mu: o.friction,
        cone: o.tolerances.cone,
        force_floor: o.tolerances.force * weight,
        impulse_floor: o.tolerances.force * plant.total_mass(),
        tol: sim.tolerance,
    };
    let x = match p.section.step_start(&sim.start) {
        Ok(x) => x,
        Err(e) => return fell(0.0, format!("no consistent start: {e}")),
    };
    let mut walk = Walk {
        p,
        law,
        clock,
        sim,
        kinematic: o.tolerances.kinematic,
        x,
        z: sim.start.clone(),
        t: 0.0,
        origin: 0.0,
        samples: vec![],
    };
    let mut steps = vec![];
    let mut outcome = Outcome::Walked;
    for step in 0..sim.steps {
        match walk.step(step) {
            Ok(record) => steps.push(record),
            Err(reason) => {
                outcome = Outcome::Fell {
                    step,
                    time: walk.t,
                    reason: reason.to_string(),
                };
                break;
            }
        }
    }
    SimResult {
        steps,
        outcome,
        samples: walk.samples,
    }
}

/// How [`largest_push`] searches: the push's direction (±1), the scan's step and end, and the
/// bisection's resolution [N s].
#[derive(Debug, Clone, Copy)]
pub struct PushSearch {
    pub sign: f64,
    pub step: f64,
    pub max: f64,
    pub resolution: f64,
}

/// The largest push (in the direction of `s.sign`, at `sim.push`'s step and phase, or step 1 at
/// 30 % of single support) after which `law` still walks every step of `sim`: pushes of
/// `step`, 2 `step`, … up to `max` until the first fall, then bisection between the last
/// recovered and the first fallen to `resolution`. Returns the largest recovered and the
/// smallest fallen (∞ when none up to `max` fell; (NaN, 0) when even no push falls). The
/// recovered set need not be an interval: this is its first boundary from zero.
pub fn largest_push(
    plant: &dyn Robot,
    o: &GaitOptions,
    orbit: &Orbit,
    clock: &Clock,
    law: &dyn FeedbackLaw,
    sim: &SimOptions,
    s: &PushSearch,
) -> (f64, f64) {
    let template = sim.push.unwrap_or(Push {
        step: 1,
        phase: 0.3,
        impulse: 0.0,
    });
    let recovers = |p: f64| {
        let sim = SimOptions {
            push: Some(Push {
                impulse: s.sign * p,
                ..template
            }),
            record: false,
            ..sim.clone()
        };
        !simulate(plant, o, orbit, clock, law, &sim).fell()
    };
    if !recovers(0.0) {
        return (f64::NAN, 0.0);
    }
    let (mut lo, mut hi) = (0.0, f64::INFINITY);
    let mut p = s.step;
    while p <= s.max + 1e-12 {
        if recovers(p) {
            lo = p;
        } else {
            hi = p;
            break;
        }
        p += s.step;
    }
    while hi.is_finite() && hi - lo > s.resolution {
        let mid = 0.5 * (lo + hi);
        if recovers(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, hi)
}
