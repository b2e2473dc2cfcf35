//! The filter line search of Wächter and Biegler (Math. Program. 106, 2006, §2.3), as in IPOPT,
//! for the SQP step: a trial point is accepted when it improves either the objective φ or the
//! constraint violation θ enough over the current point and is not dominated by an earlier
//! iterate kept in the filter. Unlike an ℓ1 merit function with a large penalty, a filter lets
//! a step that lowers φ a lot raise θ a little, which is what a descent along a curved feasible
//! set needs (collocation of a walking robot: every tangent step leaves the defects slightly
//! violated, and the next Newton step brings them back).

/// Constants of the paper (its §2.3 and IPOPT's defaults).
const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-5;
const DELTA: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
const ETA_PHI: f64 = 1e-4;
const GAMMA_ALPHA: f64 = 0.05;

#[derive(Debug, Clone)]
pub struct Filter {
    /// Pairs (θ, φ) that no trial point may be worse than in both.
    entries: Vec<(f64, f64)>,
    /// No trial point may have a violation above this.
    theta_max: f64,
    /// Below this violation an objective-decreasing step must satisfy Armijo on φ.
    theta_min: f64,
}

/// How a trial point was accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Acceptance {
    /// An "f-type" step: sufficient decrease of φ (Armijo); the filter is left as it is.
    Objective,
    /// An "h-type" step: sufficient decrease of θ or φ; the current point joins the filter.
    Violation,
}

impl Filter {
    /// A filter for a run whose starting violation is `theta0`.
    pub fn new(theta0: f64) -> Self {
        Self {
            entries: Vec::new(),
            theta_max: 1e4 * theta0.max(1.0),
            theta_min: 1e-4 * theta0.max(1.0),
        }
    }

    /// The switching condition (paper eq. 19): the step promises a decrease of φ that is
    /// large against the current violation, so φ must actually decrease.
    fn switching(&self, theta: f64, grad_d: f64, alpha: f64) -> bool {
        grad_d < 0.0 && alpha * (-grad_d).powf(S_PHI) > DELTA * theta.powf(S_THETA)
    }

    fn dominated(&self, theta: f64, phi: f64) -> bool {
        self.entries.iter().any(|&(t, p)| theta >= t && phi >= p)
    }

    /// Judges the trial (θₜ, φₜ) at step α from the current (θ, φ), where ∇φᵀd = `grad_d`.
    pub fn judge(
        &self,
        current: (f64, f64),
        grad_d: f64,
        alpha: f64,
        trial: (f64, f64),
    ) -> Option<Acceptance> {
        let ((theta, phi), (theta_t, phi_t)) = (current, trial);
        let within = theta_t.is_finite() && theta_t <= self.theta_max;
        if !within || !phi_t.is_finite() || self.dominated(theta_t, phi_t) {
            return None;
        }
        if theta <= self.theta_min && self.switching(theta, grad_d, alpha) {
            // Armijo on φ, with a little slack for round-off at a converged φ.
            let slack = 1e-14 * phi.abs().max(1.0);
            return (phi_t <= phi + ETA_PHI * alpha * grad_d + slack)
                .then_some(Acceptance::Objective);
        }
        // At θ = 0 there is no violation to reduce: "θₜ ≤ (1 − γ) θ" would accept any feasible
        // trial, uphill too; only φ may then decide (up to round-off at a converged φ).
        let slack = 1e-14 * phi.abs().max(1.0);
        let better = if theta > 0.0 {
            theta_t <= (1.0 - GAMMA_THETA) * theta || phi_t <= phi - GAMMA_PHI * theta
        } else {
            phi_t <= phi + slack
        };
        better.then_some(Acceptance::Violation)
    }

    /// Adds the margin-shifted current point after an h-type step (paper eq. 22), dropping the
    /// entries it dominates.
    pub fn add(&mut self, theta: f64, phi: f64) {
        let entry = ((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
        self.entries.retain(|&(t, p)| t < entry.0 || p < entry.1);
        self.entries.push(entry);
    }

    /// The step below which no acceptable trial can be expected (paper eq. 23): the line
    /// search then hands over to the feasibility restoration.
    pub fn alpha_min(&self, theta: f64, grad_d: f64) -> f64 {
        let mut a = GAMMA_THETA;
        if grad_d < 0.0 {
            a = a.min(GAMMA_PHI * theta / -grad_d);
            if theta <= self.theta_min {
                a = a.min(DELTA * theta.powf(S_THETA) / (-grad_d).powf(S_PHI));
            }
        }
        // At θ = 0 the formula gives 0 and backtracking would halve α until it underflows to
        // 0 and then forever (a gradient of 1e300 in one entry hung the interior point so):
        // a step below 1e-12 of the direction is no step.
        (GAMMA_ALPHA * a).max(1e-12)
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_objective_step_near_feasibility_needs_armijo() {
        let f = Filter::new(1.0);
        // Feasible point, descent direction: φ must go down by η α ∇φᵀd.
        assert_eq!(
            f.judge((0.0, 10.0), -1.0, 1.0, (1e-3, 9.0)),
            Some(Acceptance::Objective)
        );
        assert_eq!(f.judge((0.0, 10.0), -1.0, 1.0, (0.0, 10.0)), None);
    }

    #[test]
    fn a_step_that_trades_violation_for_objective_is_accepted_unless_filtered() {
        let mut f = Filter::new(1.0);
        // Far from feasible: a decrease of θ alone is enough.
        assert_eq!(
            f.judge((0.5, 1.0), 0.3, 1.0, (0.4, 1.2)),
            Some(Acceptance::Violation)
        );
        f.add(0.5, 1.0);
        // Worse in both than the stored point: rejected.
        assert_eq!(f.judge((0.3, 0.5), -0.1, 1.0, (0.6, 1.5)), None);
        // Above θ_max: rejected whatever φ.
        assert_eq!(f.judge((0.3, 0.5), -0.1, 1.0, (2e4, -1e9)), None);
    }

    #[test]
    fn entries_that_a_new_one_dominates_are_dropped() {
        let mut f = Filter::new(1.0);
        f.add(0.5, 2.0);
        f.add(0.4, 3.0);
        f.add(0.1, 1.0);
        assert_eq!(f.len(), 1);
    }
}
