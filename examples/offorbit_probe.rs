use biped::robot_adapter::GeneratedBiped;
use biped_model::off_orbit::{solve_off_orbit, Orbit};
use biped_model::solve::solve_gait;
use biped_model::GaitOptions;
fn main() {
    let r = GeneratedBiped::new(biped::find_model("five_link_biped").unwrap()).unwrap();
    let mut o = GaitOptions::default();
    o.solver.print_level = 0;
    o.control_periodicity = std::env::var("CP").is_ok();
    let sol = solve_gait(&r, &o).unwrap();
    println!("gait {} {}", sol.cost, sol.status());
    let orbit = Orbit::new(&r, &o, &sol).unwrap();
    println!("z* = {:?}", orbit.section);
    println!("liftoff acc {}", sol.verification.liftoff_acceleration);
    let sec = biped_model::off_orbit::Section::new(&r, &o);
    println!("x0 = {:?}", sec.step_start(&orbit.section).unwrap());
    println!("x*(0) = {:?}", orbit.trajectory.phases[0].states[0]);
    println!("xDS(0) = {:?}", orbit.trajectory.phases[1].states[0]);
    println!("xDS(T) = {:?}", orbit.trajectory.phases[1].states.last().unwrap());
    let mut o = o.clone();
    o.solver.max_iter = 200;
    for (k, d) in [(0usize, 0.0), (0, 0.02), (3, 0.2), (6, 0.01), (2, -0.02), (4, -0.2)] {
        let mut z = orbit.section.clone();
        z[k] += d;
        let s = solve_off_orbit(&r, &o, &orbit, &z);
        println!("dz[{k}]={d}: {} cost {:.4} it {} {:.2}s", s.status, s.cost, s.iterations, s.seconds);
    }
}
