use biped::robot_adapter::GeneratedBiped;
use biped_model::feedback::lqr::{LqrWeights, TvLqr};
use biped_model::feedback::simulation::{simulate, Push, SimOptions};
use biped_model::feedback::{Clock, FeedbackLaw, OpenLoop, Sampled};
use biped_model::off_orbit::Orbit;
use biped_model::solve::solve_gait;
use biped_model::GaitOptions;
fn main() {
    let r = GeneratedBiped::new(biped::find_model("five_link_biped").unwrap()).unwrap();
    let mut o = GaitOptions::default();
    o.solver.print_level = 0;
    o.min_front_force = std::env::var("NF").map(|v| v.parse().unwrap()).unwrap_or(40.0);
    o.control_periodicity = std::env::var("NOCP").is_err();
    o.friction = std::env::var("MU").map(|v| v.parse().unwrap()).unwrap_or(0.7); o.clearance = std::env::var("CL").map(|v| v.parse().unwrap()).unwrap_or(0.02);
    o.min_touchdown_descent = std::env::var("VMIN").map(|v| v.parse().unwrap()).unwrap_or(0.1);
    let sol = solve_gait(&r, &o).unwrap();
    println!("gait {} {} vtd {:?}", sol.cost, sol.status(), sol.verification.touchdown_velocity);
    let orbit = Orbit::new(&r, &o, &sol).unwrap();
    let clock = Clock::new(&orbit, 1000.0);
    {
        let ds = biped_model::double_support::DoubleSupport::new(&r, orbit.actuated.clone(), 0.8);
        let p2 = &orbit.trajectory.phases[1];
        for i in [0, p2.states.len() / 2, p2.states.len() - 1] {
            println!("DS point {i}: reactions {:?}", ds.reactions(&p2.states[i], &p2.controls[i]).unwrap());
            let nq = 5; let x = &p2.states[i];
            println!("   feet: stance {:?} swing {:?}", biped_model::Robot::foot_position(&r, &x[..nq], biped_model::Foot::Stance), biped_model::Robot::foot_position(&r, &x[..nq], biped_model::Foot::Swing));
        }
        println!("min normal {:?}, liftoff acc {}", sol.verification.min_normal_force, sol.verification.liftoff_acceleration);
    }
    let t0 = std::time::Instant::now();
    let lqr = TvLqr::new(&r, &o, &orbit, &clock, LqrWeights::default()).unwrap();
    println!("lqr built in {:?}, {} periods", t0.elapsed(), lqr.periods);
    println!("closed: {:?}", lqr.multipliers(true).iter().map(|c| c.norm()).collect::<Vec<_>>());
    println!("open: {:?}", lqr.multipliers(false).iter().map(|c| c.norm()).collect::<Vec<_>>());
    let ol = OpenLoop { nominal: Sampled::new(&orbit.trajectory.phases, &clock) };
    let laws: Vec<&dyn FeedbackLaw> = vec![&ol, &lqr];
    {
        let mut po = o.clone(); po.friction = 0.8;
        let res = simulate(&r, &po, &orbit, &clock, &lqr, &SimOptions { steps: 1, start: orbit.section.clone(), push: None, tolerance: 1e-9, record: true });
        let ds = biped_model::double_support::DoubleSupport::new(&r, orbit.actuated.clone(), 0.8);
        for (i, s) in res.samples.iter().enumerate() {
            if i % 50 == 0 || (s.phase == 1 && i % 10 == 0) {
                let xs = lqr.nominal.state(s.phase, if s.phase == 0 { i } else { i - clock.ticks[0] });
                let dev = s.x.iter().zip(xs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                let f = if s.phase == 1 { format!("{:?}", ds.reactions(&s.x, &s.u).unwrap()) } else { String::new() };
                let fnom = if s.phase == 1 { let k = i - clock.ticks[0]; format!("{:?}", ds.reactions(xs, lqr.nominal.control(1, k)).unwrap()) } else { String::new() };
                println!("t {:.3} ph {} dev {:.2e} u {:?} F {} Fnom {}", s.t, s.phase, dev, s.u.iter().map(|v| (v * 10.0).round() / 10.0).collect::<Vec<_>>(), f, fnom);
            }
        }
        println!("{:?}", res.outcome);
    }
    for push in [None, Some(Push { step: 1, phase: 0.3, impulse: 5.0 }), Some(Push { step: 1, phase: 0.3, impulse: -5.0 }), Some(Push { step: 1, phase: 0.3, impulse: 15.0 })] {
        for law in &laws {
            let t0 = std::time::Instant::now();
            let mut po = o.clone(); po.friction = 0.8;
            let res = simulate(&r, &po, &orbit, &clock, *law, &SimOptions { steps: 10, start: orbit.section.clone(), push, tolerance: 1e-9, record: false });
            println!("{:?} {}: {} steps {:?} in {:?}", push.map(|p| p.impulse), law.name(), res.steps.len(), res.outcome, t0.elapsed());
            for s in &res.steps { print!("{:.1}/{:.3} ", s.cost, (s.z_end.iter().zip(&orbit.section).map(|(a,b)| (a-b).abs()).fold(0.0, f64::max))); }
            println!();
        }
    }
}
#[allow(dead_code)]
fn unused() {}
