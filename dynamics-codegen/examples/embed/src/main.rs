//! Simulates a pendulum with the generated dynamics and prints its energy drift (semi-implicit
//! Euler at 1 ms: a bounded O(h) energy error, about 3e-3 J here, is the integrator's, not the
//! model's).

include!(concat!(env!("OUT_DIR"), "/pendulum.rs"));

use nalgebra::SVector;

fn main() {
    let (mut q, mut qd) = (SVector::<f64, 1>::new(1.0), SVector::<f64, 1>::zeros());
    let tau = SVector::<f64, 1>::zeros();
    let energy = |q: &SVector<f64, 1>, qd: &SVector<f64, 1>| pendulum::kinetic_energy(q, qd) + pendulum::potential_energy(q);
    let e0 = energy(&q, &qd);
    let h = 1e-3;
    for _ in 0..1000 {
        // semi-implicit Euler
        qd += h * pendulum::aba(&q, &qd, &tau);
        q += h * qd;
    }
    let [tip] = pendulum::contact_positions(&q);
    println!("after 1 s: q = {:.6}, tip at ({:.4}, {:.4}), energy drift {:.2e}", q[0], tip[0], tip[1], energy(&q, &qd) - e0);
}
