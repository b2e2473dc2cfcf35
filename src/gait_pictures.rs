//! The gait's pictures: the charts (joint angles, torques, ground reactions, phase
//! portrait), the stick-figure filmstrip and the animations, drawn from the model's link
//! placements.

use crate::gait_evaluation::Sample;
use crate::plots::{
    animated_gif, animated_svg, write_charts, write_filmstrip, Chart, Frame, Series,
};
use crate::robot_adapter::{GeneratedBiped, Side};
use biped_model::options::GaitOptions;
use biped_model::solve::GaitSolution;
use biped_model::Robot;
use plotters::style::RGBColor;
use std::path::Path;

/// Leg colours: the stance leg of the first half step, the other leg, the rest of the body.
pub(crate) const LEG_A: RGBColor = RGBColor(31, 119, 180);
pub(crate) const LEG_B: RGBColor = RGBColor(214, 39, 40);
pub(crate) const TORSO: RGBColor = RGBColor(40, 40, 40);

/// The stick figure at configuration q, shifted by `dx`: one line per drawn segment of a link
/// (from the model's generated link placements), always in the same order and colour — the
/// links of the first half step's stance side in leg A's, their partners in leg B's, the rest
/// in the torso's. The legs exchange the stance and swing roles every half step, so in a
/// `swapped` half step leg A is the swing leg: each line then follows its physical body.
pub(crate) fn frame(robot: &GeneratedBiped, q: &[f64], dx: f64, swapped: bool) -> Frame {
    Frame {
        lines: robot
            .figure(q, swapped)
            .into_iter()
            .map(|(line, side)| {
                let colour = match side {
                    Side::Stance => LEG_A,
                    Side::Swing => LEG_B,
                    Side::Body => TORSO,
                };
                (line.iter().map(|p| (p[0] + dx, p[1])).collect(), colour)
            })
            .collect(),
    }
}

/// Plots, the filmstrip and the animation of a gait (files written into `dir`).
pub(crate) fn pictures(
    dir: &Path,
    robot: &GeneratedBiped,
    opts: &GaitOptions,
    sol: &GaitSolution,
    samples: &[Sample],
) -> Result<Vec<String>, String> {
    let names = robot.joint_names();
    let nq = robot.nq();
    let touchdown = sol.phase_durations[0];
    let curve = |name: String, f: &dyn Fn(&Sample) -> f64| Series {
        name,
        points: samples.iter().map(|s| (s.t, f(s))).collect(),
    };
    let title = |what: &str| {
        format!(
            "{what} — {}, step {} m in {} s",
            robot.name(),
            opts.step_length,
            opts.duration
        )
    };
    let charts = vec![
        Chart {
            file: PLOTS[0].0,
            title: title(PLOTS[0].1),
            x_label: "t [s]",
            y_label: "q [rad]",
            series: (0..nq)
                .map(|j| curve(names[j].clone(), &|s| s.q[j]))
                .collect(),
            markers: vec![touchdown],
        },
        Chart {
            file: PLOTS[1].0,
            title: title(PLOTS[1].1),
            x_label: "t [s]",
            y_label: "u [N m]",
            series: sol
                .actuated
                .iter()
                .enumerate()
                .map(|(k, &j)| curve(names[j].clone(), &|s| s.u[k]))
                .collect(),
            markers: vec![touchdown],
        },
        Chart {
            file: PLOTS[2].0,
            title: title(PLOTS[2].1),
            x_label: "t [s]",
            y_label: "F [N]",
            series: vec![
                curve("stance foot F_x".into(), &|s| s.stance_force[0]),
                curve("stance foot F_y".into(), &|s| s.stance_force[1]),
                curve("swing foot F_x".into(), &|s| s.swing_force[0]),
                curve("swing foot F_y".into(), &|s| s.swing_force[1]),
            ],
            markers: vec![touchdown],
        },
        Chart {
            file: PLOTS[3].0,
            title: title(PLOTS[3].1),
            x_label: "q [rad]",
            y_label: "q̇ [rad/s]",
            series: (0..nq)
                .map(|j| Series {
                    name: names[j].clone(),
                    points: samples.iter().map(|s| (s.q[j], s.qd[j])).collect(),
                })
                .collect(),
            markers: vec![],
        },
    ];
    let mut files = write_charts(dir, &charts)?;
    // Half step k is the first relabelled (legs exchanged when k is odd), k step lengths on.
    let at = |t: f64| -> &Sample {
        let k = samples.partition_point(|s| s.t < t).min(samples.len() - 1);
        &samples[k]
    };
    let (half_steps, per_strip) = (4, 6);
    let strip: Vec<Frame> = (0..half_steps * per_strip)
        .map(|k| {
            let half = k / per_strip;
            let t = opts.duration * (k % per_strip) as f64 / per_strip as f64;
            frame(
                robot,
                &at(t).q,
                half as f64 * opts.step_length,
                half % 2 == 1,
            )
        })
        .collect();
    files.extend(write_filmstrip(
        dir,
        "walking",
        &title(&format!(
            "{half_steps} half steps, every 1/{per_strip} of a half step (blue and red: the two legs)"
        )),
        &strip,
    )?);
    // The animation: two half steps (one stride) per loop, the camera following the body at the
    // mean speed while the ground ticks scroll back by one stride, so the loop is seamless.
    let per_half = 40;
    let speed = opts.step_length / opts.duration;
    let moving: Vec<Frame> = (0..2 * per_half)
        .map(|k| {
            let second = k >= per_half;
            let t = opts.duration * (k % per_half) as f64 / per_half as f64;
            let dx = if second { opts.step_length } else { 0.0 };
            let time = opts.duration * k as f64 / per_half as f64;
            frame(robot, &at(t).q, dx - speed * time, second)
        })
        .collect();
    let (period, advance) = (2.0 * opts.duration, 2.0 * opts.step_length);
    let path = dir.join("walking_animation.svg");
    std::fs::write(&path, animated_svg(&moving, period, advance))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    files.push("walking_animation.svg".into());
    let half_rate: Vec<Frame> = moving.into_iter().step_by(2).collect();
    let gif = animated_gif(&half_rate, period, advance)?;
    let path = dir.join("walking_animation.gif");
    std::fs::write(&path, gif).map_err(|e| format!("{}: {e}", path.display()))?;
    files.push("walking_animation.gif".into());
    Ok(files)
}

/// The line charts `biped walk` draws, each as PNG and SVG: file stem and what it shows (the
/// chart's title and the page's caption). The filmstrip `walking` is drawn besides them.
pub(crate) const PLOTS: [(&str, &str); 4] = [
    ("joint_angles", "joint angles"),
    ("torques", "joint torques"),
    ("ground_reactions", "ground reactions on the robot"),
    ("phase_portrait", "phase portrait"),
];
