//! Pendulum swing-up as an optimal-control problem (θ̈ = u − sin θ, |u| ≤ 1 < g/l so it has to
//! pump, from rest at 0 to rest at π in 5 s, min ∫u² dt) — for collocation tests and benches.
use optimizer::collocation::ocp::{equalities, Endpoints};
use optimizer::collocation::{Duration, Guess, Ocp, Phase, PhaseSpec};
use optimizer::EvalResult;

/// Pendulum θ̈ = u − sin θ (g/l = 1).
pub struct Pendulum;
impl Phase for Pendulum {
    fn num_states(&self) -> usize {
        2
    }
    fn num_controls(&self) -> usize {
        1
    }
    fn dynamics(&self, _: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        xd[0] = x[1];
        xd[1] = u[0] - x[0].sin();
        Ok(())
    }
    fn lagrange(&self, _x: &[f64], u: &[f64]) -> f64 {
        u[0] * u[0]
    }
}

pub fn swing_up(segments: usize, guess: Guess) -> Ocp<'static> {
    static END: std::sync::OnceLock<Box<dyn optimizer::collocation::Boundary + Sync + Send>> =
        std::sync::OnceLock::new();
    let b: &'static dyn optimizer::collocation::Boundary = END
        .get_or_init(|| {
            Box::new(equalities(4, |e: &Endpoints, o: &mut [f64]| {
                let (a, f) = (e.initial_state(0), e.final_state(0));
                o.copy_from_slice(&[a[0], a[1], f[0] - std::f64::consts::PI, f[1]]);
                Ok(())
            }))
        })
        .as_ref();
    let spec = PhaseSpec::new(&Pendulum, segments, Duration::Fixed(5.0))
        .control_bounds(vec![-1.0], vec![1.0])
        .guess(guess);
    Ocp::new(vec![spec]).boundary(b)
}
