//! The Panda compiled from its URDF by this crate's build.rs, checked with its own generated
//! functions: M symmetric positive definite, ABA = M⁻¹(τ − h), the exact ABA derivatives
//! against central differences of the ABA, and the energy of a passive motion conserved.
//! Exits non-zero when a check fails.

include!(concat!(env!("OUT_DIR"), "/panda.rs"));

use nalgebra::SVector;

type V = SVector<f64, 7>;

fn main() {
    let mut failed = false;
    let mut check = |what: &str, ok: bool, detail: String| {
        println!("{} {what}: {detail}", if ok { "ok  " } else { "FAIL" });
        failed |= !ok;
    };
    let q = V::from([0.1, -0.4, 0.3, -1.2, 0.5, 0.9, -0.2]);
    let qd = V::from([0.3, 0.1, -0.2, 0.4, -0.5, 0.2, 0.1]);
    let tau = V::from([1.0, -2.0, 0.5, 3.0, -0.1, 0.2, 0.05]);
    let m = panda::mass_matrix(&q);
    let sym = (m - m.transpose()).amax();
    let chol = m.cholesky();
    check(
        "M symmetric positive definite",
        sym < 1e-12 && chol.is_some(),
        format!("asymmetry {sym:.1e}"),
    );
    let qdd = panda::aba(&q, &qd, &tau);
    let via_m = chol
        .map(|c| c.solve(&(tau - panda::bias(&q, &qd))))
        .unwrap_or(V::zeros());
    let e = (qdd - via_m).amax();
    check(
        "ABA = M⁻¹(τ − h)",
        e < 1e-9 * (1.0 + qdd.amax()),
        format!("max |Δ| {e:.1e}"),
    );
    let d = panda::aba_derivatives(&q, &qd, &tau);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for j in 0..7 {
        let mut e = V::zeros();
        e[j] = h;
        let fd = (panda::aba(&(q + e), &qd, &tau) - panda::aba(&(q - e), &qd, &tau)) / (2.0 * h);
        worst = worst.max((fd - d.dq.column(j)).amax() / (1.0 + fd.amax()));
    }
    check(
        "∂q̈/∂q against central differences",
        worst < 1e-6,
        format!("worst relative {worst:.1e}"),
    );
    let energy = |q: &V, qd: &V| panda::kinetic_energy(q, qd) + panda::potential_energy(q);
    let (mut x, mut v) = (q, qd);
    let e0 = energy(&x, &v);
    let dt = 1e-3;
    for _ in 0..500 {
        // RK4 on (q, q̇) with τ = 0
        let f = |x: &V, v: &V| (*v, panda::aba(x, v, &V::zeros()));
        let (k1x, k1v) = f(&x, &v);
        let (k2x, k2v) = f(&(x + 0.5 * dt * k1x), &(v + 0.5 * dt * k1v));
        let (k3x, k3v) = f(&(x + 0.5 * dt * k2x), &(v + 0.5 * dt * k2v));
        let (k4x, k4v) = f(&(x + dt * k3x), &(v + dt * k3v));
        x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    // RK4's own error at 1 ms is ~1e-8 of the energy here.
    let drift = (energy(&x, &v) - e0).abs() / (1.0 + e0.abs());
    check(
        "energy of 0.5 s of passive motion (RK4, 1 ms)",
        drift < 1e-6,
        format!("relative drift {drift:.1e}"),
    );
    println!(
        "panda: {} dofs ({}), effort limits {:?} N m",
        panda::NQ,
        panda::JOINT_NAMES.join(", "),
        panda::EFFORT_LIMIT
    );
    std::process::exit(i32::from(failed));
}
