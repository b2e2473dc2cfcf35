//! Steps walked from a star of perturbed starts around the design orbit's lift-off, under the
//! LQR and the LQR with its torques projected onto the feet's cones.
//!
//! `cargo run --release --example region_of_attraction -- [SCALE] [ANGLE RATE TORQUE]`: each
//! start offsets one section coordinate by ±SCALE × (0.002, 0.01, 0.01 rad; 0.1, 0.05, 0.05
//! rad/s; 0.002 m), 10 steps each; the LQR's Bryson weights default to `LqrWeights::default()`.

use biped::robot_adapter::GeneratedBiped;
use biped_model::feedback::contact_projection::ContactProjection;
use biped_model::feedback::lqr::{LqrWeights, TvLqr};
use biped_model::feedback::simulation::{simulate, Outcome, SimOptions};
use biped_model::feedback::{design_orbit, Clock, FeedbackLaw};

const OFFSETS: [f64; 7] = [0.002, 0.01, 0.01, 0.1, 0.05, 0.05, 0.002];

fn main() -> Result<(), String> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().map_err(|e| format!("{s}: {e}")))
        .collect::<Result<_, _>>()?;
    let scale = args.first().copied().unwrap_or(1.0);
    let weights = match args.get(1..4) {
        Some(w) => LqrWeights {
            angle: w[0],
            rate: w[1],
            torque: w[2],
        },
        None => LqrWeights::default(),
    };
    let robot = GeneratedBiped::new(
        biped::find_model("five_link_biped").ok_or("no five_link_biped model")?,
    )?;
    let plant_options = biped_model::GaitOptions::default();
    let (design, orbit) = design_orbit(&robot, &plant_options)?;
    let plant = biped_model::GaitOptions {
        friction: plant_options.friction,
        ..design.clone()
    };
    let clock = Clock::new(&orbit, 1000.0);
    let lqr = TvLqr::new(&robot, &design, &orbit, &clock, weights)?;
    let cones = ContactProjection::for_design(&lqr, &robot, &design, &orbit, &clock);
    println!(
        "weights {weights:?}; LQR |λ|max {:.3e}; scale {scale}",
        lqr.multipliers(true)[0].norm()
    );
    for law in [&lqr as &dyn FeedbackLaw, &cones] {
        let (mut walked, mut line) = (0, String::new());
        for (k, sign) in (0..7).flat_map(|k| [(k, 1.0), (k, -1.0)]) {
            let mut start = orbit.section.clone();
            start[k] += sign * scale * OFFSETS[k];
            let sim = SimOptions {
                steps: 10,
                start,
                push: None,
                tolerance: 1e-9,
                record: false,
            };
            let res = simulate(&robot, &plant, &orbit, &clock, law, &sim);
            walked += usize::from(!res.fell());
            line += &format!(
                " {k}{}:{}",
                if sign > 0.0 { '+' } else { '-' },
                res.steps.len()
            );
            if let Outcome::Fell { step, reason, .. } = &res.outcome {
                eprintln!("  {} from {k}{sign:+}: step {step}: {reason}", law.name());
            }
        }
        println!(
            "{:<28} walked 10 steps from {walked:2} of 14 starts;{line}",
            law.name()
        );
    }
    Ok(())
}
