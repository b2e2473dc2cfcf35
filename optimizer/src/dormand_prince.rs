//! Dormand–Prince 5(4) with adaptive steps: the independent integrator that checks collocated
//! trajectories (it shares nothing with the collocation schemes but the right-hand side).

use crate::nlp::EvalError;

#[derive(Debug, Clone, Copy)]
pub struct IntegrationStats {
    pub steps: usize,
    pub rejected: usize,
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights (= last row of A) and the embedded 4th-order ones.
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// The right-hand side ẋ = f(t, x), written into its third argument.
pub type Rhs<'a> = dyn FnMut(f64, &[f64], &mut [f64]) -> Result<(), EvalError> + 'a;

/// Integrates ẋ = f(t, x) from t0 to t1 with relative and absolute tolerance `tol`.
pub fn integrate(
    f: &mut Rhs,
    t0: f64,
    t1: f64,
    x0: &[f64],
    tol: f64,
) -> Result<(Vec<f64>, IntegrationStats), EvalError> {
    let n = x0.len();
    let mut x = x0.to_vec();
    let mut t = t0;
    let span = t1 - t0;
    let mut h = span / 16.0;
    let mut k = vec![vec![0.0; n]; 7];
    let mut xs = vec![0.0; n];
    let mut stats = IntegrationStats {
        steps: 0,
        rejected: 0,
    };
    f(t, &x, &mut k[0])?;
    while (t1 - t) * span.signum() > 1e-14 * span.abs() {
        if (t + h - t1) * span.signum() > 0.0 {
            h = t1 - t;
        }
        for s in 1..7 {
            for i in 0..n {
                xs[i] = x[i] + h * (0..s).map(|j| A[s][j] * k[j][i]).sum::<f64>();
            }
            f(t + C[s] * h, &xs, &mut k[s])?;
        }
        // xs now holds the 5th-order solution (stage 7 is evaluated at it: FSAL).
        let mut err = 0.0f64;
        for i in 0..n {
            let e = h * (0..7).map(|j| (B5[j] - B4[j]) * k[j][i]).sum::<f64>();
            let sc = tol * (1.0 + x[i].abs().max(xs[i].abs()));
            err = err.max((e / sc).abs());
        }
        if err <= 1.0 {
            t += h;
            x.copy_from_slice(&xs);
            let last = k[6].clone();
            k[0].copy_from_slice(&last);
            stats.steps += 1;
        } else {
            stats.rejected += 1;
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        h *= factor;
        if h.abs() < 1e-14 * span.abs().max(1e-300) {
            return Err(EvalError(format!("step size underflow at t = {t}")));
        }
        if stats.steps + stats.rejected > 1_000_000 {
            return Err(EvalError(format!("too many steps at t = {t}")));
        }
    }
    Ok((x, stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_to_tolerance() {
        // ẍ = −x from (1, 0): x(t) = cos t.
        let mut f = |_t: f64, x: &[f64], xd: &mut [f64]| {
            xd[0] = x[1];
            xd[1] = -x[0];
            Ok(())
        };
        let (x, stats) = integrate(&mut f, 0.0, 10.0, &[1.0, 0.0], 1e-10).unwrap();
        assert!(
            (x[0] - 10f64.cos()).abs() < 1e-8 && (x[1] + 10f64.sin()).abs() < 1e-8,
            "{x:?}"
        );
        assert!(stats.steps > 10 && stats.steps < 2000, "{stats:?}");
        // Fifth order: a looser tolerance takes far fewer steps.
        let (_, loose) = integrate(&mut f, 0.0, 10.0, &[1.0, 0.0], 1e-5).unwrap();
        assert!(loose.steps * 5 < stats.steps, "{loose:?} vs {stats:?}");
    }
}
