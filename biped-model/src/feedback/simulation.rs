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
use crate::collision::Touchdown;
use crate::double_support::{ground_force, DoubleSupport};
use crate::leg_swap::apply;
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

/// Where the phase stands after a tick.
enum Event {
    None,
    /// After this much of the tick.
    Touchdown(f64),
    Fall(String),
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
    force_floor: f64,
    impulse_floor: f64,
    tol: f64,
}

impl Plant<'_> {
    fn nq(&self) -> usize {
        self.robot.nq()
    }

    fn flow(&self, phase: usize, x: &[f64], u: &[f64], h: f64) -> Result<Vec<f64>, String> {
        let p: &dyn Phase = if phase == 0 { &self.ss } else { &self.ds };
        let mut f = |t: f64, x: &[f64], xd: &mut [f64]| p.dynamics(t, x, u, xd);
        integrate(&mut f, 0.0, h, x, self.tol)
            .map(|r| r.0)
            .map_err(|e| format!("integration failed: {e}"))
    }

    fn swing_height(&self, x: &[f64]) -> f64 {
        self.robot.foot_position(&x[..self.nq()], Foot::Swing)[1]
    }

    fn in_cone(&self, f: [f64; 2], floor: f64) -> bool {
        f[1] >= -floor && f[0].abs() <= self.mu * f[1].max(0.0) * 1.01 + floor
    }

    /// The body (every skeleton point but the feet) above the ground.
    fn body_down(&self, x: &[f64]) -> Option<String> {
        for (l, line) in self.robot.skeleton(&x[..self.nq()]).iter().enumerate() {
            for (i, p) in line.iter().enumerate() {
                let foot = l == 0 && (i == 0 || i + 1 == line.len());
                if !foot && p[1] < 0.0 {
                    return Some(format!(
                        "the body touches the ground (point {i} of line {l})"
                    ));
                }
            }
        }
        None
    }

    /// Single support over one tick: the touch-down if it happens within it (located by
    /// bisection), or a fall.
    fn single_support_tick(
        &self,
        x: &[f64],
        u: &[f64],
        h: f64,
        armed: bool,
    ) -> Result<(Vec<f64>, Event), String> {
        match self.ss.stance_reaction(x, u) {
            Ok(f) if self.in_cone(f, self.force_floor) => {}
            Ok(f) => {
                return Ok((
                    x.to_vec(),
                    Event::Fall(format!(
                        "the stance foot's reaction ({:.1}, {:.1}) N leaves the friction cone",
                        f[0], f[1]
                    )),
                ))
            }
            Err(e) => return Err(e.to_string()),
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
            return Ok((self.flow(0, x, u, hi)?, Event::Touchdown(hi)));
        }
        if let Some(why) = self.body_down(&next) {
            return Ok((next, Event::Fall(why)));
        }
        Ok((next, Event::None))
    }

    /// Both feet's reactions in double support: (front, rear).
    fn reactions(&self, x: &[f64], u: &[f64]) -> Result<([f64; 2], [f64; 2]), String> {
        let nq = self.nq();
        let (qdd, front) = self.ds.front_contact(x, u).map_err(|e| e.to_string())?;
        let total = ground_force(self.robot, &x[..nq], &x[nq..], &qdd);
        Ok((front, [total[0] - front[0], total[1] - front[1]]))
    }

    /// (A q, A q̇).
    fn relabelled(&self, x: &[f64]) -> Vec<f64> {
        let nq = self.nq();
        let a = self.robot.leg_swap();
        apply(&a, &x[..nq])
            .into_iter()
            .chain(apply(&a, &x[nq..]))
            .collect()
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
    let mut result = SimResult {
        steps: vec![],
        outcome: Outcome::Walked,
        samples: vec![],
    };
    let fall = |r: &mut SimResult, step: usize, time: f64, reason: String| {
        r.outcome = Outcome::Fell { step, time, reason };
    };
    if orbit.trajectory.phases[0].states[0].len() != 2 * plant.nq() {
        fall(
            &mut result,
            0,
            0.0,
            format!(
                "the plant has {} joints, the law's model {}",
                plant.nq(),
                orbit.trajectory.phases[0].states[0].len() / 2
            ),
        );
        return result;
    }
    let weight = plant.total_mass() * plant.gravity();
    let mut touchdown = Touchdown::for_gait(plant, o, (0..plant.nq()).collect());
    touchdown.relaxed = false;
    let release = Touchdown {
        rear_held: false,
        ..Touchdown::for_gait(plant, o, (0..plant.nq()).collect())
    };
    let p = Plant {
        robot: plant,
        ss: SingleSupport::new(plant, orbit.actuated.clone(), o.friction),
        ds: DoubleSupport::new(plant, orbit.actuated.clone(), o.friction),
        section: Section::new(plant, o),
        touchdown,
        release,
        liftoff: Liftoff {
            robot: plant,
            actuated: orbit.actuated.clone(),
            phase: 0,
        },
        mu: o.friction,
        force_floor: o.tolerances.force * weight,
        impulse_floor: o.tolerances.force * plant.total_mass(),
        tol: sim.tolerance,
    };
    let nq = plant.nq();
    let mut z = sim.start.clone();
    let mut x = match p.section.step_start(&z) {
        Ok(x) => x,
        Err(e) => {
            fall(&mut result, 0, 0.0, format!("no consistent start: {e}"));
            return result;
        }
    };
    let (mut t, mut origin) = (0.0, 0.0);
    let u_sq = |u: &[f64]| u.iter().map(|v| v * v).sum::<f64>();
    'steps: for step in 0..sim.steps {
        let mut cost = 0.0;
        // Single support.
        let (mut armed, mut tick) = (false, 0usize);
        let push_tick = sim
            .push
            .filter(|push| push.step == step)
            .map(|push| (push.phase * clock.ticks[0] as f64).round() as usize);
        let (t_single, step_length) = loop {
            if Some(tick) == push_tick {
                x = p.push(&x, sim.push.unwrap().impulse);
            }
            let ctx = LawContext {
                phase: 0,
                tick,
                z_step: &z,
            };
            let u = law.control(&ctx, &x);
            let h = clock.dt[0];
            if sim.record {
                result.samples.push(Sample {
                    t,
                    step,
                    phase: 0,
                    x: x.clone(),
                    u: u.clone(),
                    origin,
                });
            }
            let (next, event) = match p.single_support_tick(&x, &u, h, armed) {
                Ok(r) => r,
                Err(e) => {
                    fall(&mut result, step, t, e);
                    break 'steps;
                }
            };
            x = next;
            armed = armed || p.swing_height(&x) > 1e-3;
            match event {
                Event::Touchdown(dt) => {
                    cost += u_sq(&u) * dt;
                    t += dt;
                    break (
                        tick as f64 * h + dt,
                        plant.foot_position(&x[..nq], Foot::Swing)[0],
                    );
                }
                Event::Fall(why) => {
                    fall(&mut result, step, t, why);
                    break 'steps;
                }
                Event::None => {}
            }
            cost += u_sq(&u) * h;
            t += h;
            tick += 1;
            if tick > 2 * clock.ticks[0] {
                fall(
                    &mut result,
                    step,
                    t,
                    "the swing foot never reaches the ground".into(),
                );
                break 'steps;
            }
        };
        if step_length <= 0.0 {
            fall(
                &mut result,
                step,
                t,
                format!(
                    "the swing foot scuffs the ground {:.3} m behind the stance foot",
                    -step_length
                ),
            );
            break;
        }
        // The impact.
        let imp = match p.touchdown.apply(&x[..nq], &x[nq..]) {
            Ok(i) => i,
            Err(e) => {
                fall(&mut result, step, t, e.to_string());
                break;
            }
        };
        if !p.in_cone(imp.front, p.impulse_floor) {
            fall(
                &mut result,
                step,
                t,
                format!(
                    "the landing foot's impulse ({:.3}, {:.3}) N s leaves the friction cone",
                    imp.front[0], imp.front[1]
                ),
            );
            break;
        }
        let mut t_double = 0.0;
        if imp.rear[1] < -p.impulse_floor {
            // The ground cannot pull the rear foot down: it leaves with the impact.
            let free = match p.release.apply(&x[..nq], &x[nq..]) {
                Ok(i) => i,
                Err(e) => {
                    fall(&mut result, step, t, e.to_string());
                    break;
                }
            };
            if free.rear_velocity[1] < 0.0 || !p.in_cone(free.front, p.impulse_floor) {
                fall(
                    &mut result,
                    step,
                    t,
                    "the impact drives the rear foot into the ground".into(),
                );
                break;
            }
            x[nq..].copy_from_slice(&free.qd_plus);
        } else {
            if !p.in_cone(imp.rear, p.impulse_floor) {
                fall(
                    &mut result,
                    step,
                    t,
                    "the rear foot's impulse leaves the friction cone".into(),
                );
                break;
            }
            x[nq..].copy_from_slice(&imp.qd_plus);
            // Double support until the rear foot can leave.
            let mut tick = 0usize;
            let limit = clock.ticks[1] + clock.ticks[1] / 2 + 1;
            loop {
                let ctx = LawContext {
                    phase: 1,
                    tick,
                    z_step: &z,
                };
                let u = law.control(&ctx, &x);
                let (front, rear) = match p.reactions(&x, &u) {
                    Ok(r) => r,
                    Err(e) => {
                        fall(&mut result, step, t, e);
                        break 'steps;
                    }
                };
                if front[1] < -p.force_floor || !p.in_cone(front, p.force_floor) {
                    fall(&mut result, step, t, format!(
                        "in double support the front foot's reaction ({:.1}, {:.1}) N leaves the cone",
                        front[0], front[1]
                    ));
                    break 'steps;
                }
                // A rear foot unloaded below 1 % of body weight is leaving (its last newtons
                // may not hold friction: it lifts rather than slides).
                let rear_leaves = rear[1] <= 0.01 * weight;
                if !rear_leaves && !p.in_cone(rear, p.force_floor) {
                    fall(&mut result, step, t, format!(
                        "in double support the rear foot's reaction ({:.1}, {:.1}) N leaves the cone",
                        rear[0], rear[1]
                    ));
                    break 'steps;
                }
                if tick >= clock.ticks[1] || rear_leaves {
                    let zn = p.section.coordinates(&x);
                    let xn = p.relabelled(&x);
                    let un = law.control(
                        &LawContext {
                            phase: 0,
                            tick: 0,
                            z_step: &zn,
                        },
                        &xn,
                    );
                    let up = p
                        .liftoff
                        .foot_acceleration(&xn[..nq], &xn[nq..], &un)
                        .map(|(a, _)| a[1] >= -o.tolerances.kinematic)
                        .unwrap_or(false);
                    if up || rear_leaves {
                        break;
                    }
                    if tick >= limit {
                        fall(
                            &mut result,
                            step,
                            t,
                            "the rear foot cannot leave the ground".into(),
                        );
                        break 'steps;
                    }
                }
                if sim.record {
                    result.samples.push(Sample {
                        t,
                        step,
                        phase: 1,
                        x: x.clone(),
                        u: u.clone(),
                        origin,
                    });
                }
                let h = clock.dt[1];
                x = match p.flow(1, &x, &u, h) {
                    Ok(x) => x,
                    Err(e) => {
                        fall(&mut result, step, t, e);
                        break 'steps;
                    }
                };
                if let Some(why) = p.body_down(&x) {
                    fall(&mut result, step, t, why);
                    break 'steps;
                }
                cost += u_sq(&u) * h;
                t += h;
                t_double += h;
                tick += 1;
            }
        }
        z = p.section.coordinates(&x);
        x = p.relabelled(&x);
        origin += step_length;
        result.steps.push(StepRecord {
            single_support: t_single,
            double_support: t_double,
            cost,
            step_length,
            z_end: z.clone(),
        });
    }
    result
}
