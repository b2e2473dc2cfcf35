//! The output page `walk-output/index.html` in a real headless browser: every picture decodes,
//! and a screenshot shows what a person should see (the status badge, both legs' colours in the
//! animation, the plots). Runs where a Chromium is installed (`BIPED_BROWSER`, or `chromium`,
//! `chromium-browser`, `google-chrome` on the PATH); elsewhere it says so and passes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn browser() -> Option<PathBuf> {
    if let Some(b) = std::env::var_os("BIPED_BROWSER") {
        return Some(PathBuf::from(b));
    }
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|b| std::env::split_paths(&path).map(move |d| d.join(b)))
        .find(|p| p.is_file())
}

fn headless(browser: &Path, extra: &[&str], page: &Path) -> std::process::Output {
    Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
        ])
        .args(["--virtual-time-budget=4000", "--window-size=1400,1800"])
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("the browser runs")
}

/// Pixels of the screenshot region (fractions of the width and height) close to `colour`.
fn count(img: &image::RgbImage, region: [f64; 4], colour: [u8; 3]) -> usize {
    let (w, h) = (img.width() as f64, img.height() as f64);
    let [x0, y0, x1, y1] = region;
    let mut n = 0;
    for y in (y0 * h) as u32..(y1 * h) as u32 {
        for x in (x0 * w) as u32..(x1 * w) as u32 {
            let p = img.get_pixel(x, y).0;
            if (0..3).all(|k| (p[k] as i32 - colour[k] as i32).abs() < 40) {
                n += 1;
            }
        }
    }
    n
}

/// One default walk's output, shared by the tests of this file.
fn output() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("biped-html-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let run = Command::new(env!("CARGO_BIN_EXE_biped"))
            .args(["walk", "--quiet", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        dir
    })
}

#[test]
fn animation_colours_follow_the_legs() {
    // The defect: each polyline kept the colour of the first frame while the polylines were the
    // stance and swing roles, so the legs swapped colours every half step. Bound to the legs,
    // each coloured line (a shin or a thigh) moves continuously through the whole loop, every
    // point of it (at a role change a shin's foot would jump by a step length).
    let svg = std::fs::read_to_string(output().join("walking_animation.svg")).unwrap();
    let legs: Vec<&str> = svg
        .split("<polyline")
        .skip(1)
        .filter(|p| p.contains("#1f77b4") || p.contains("#d62728"))
        .collect();
    assert_eq!(legs.len(), 4, "a shin and a thigh per leg");
    for leg in legs {
        let values = leg
            .split("values=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let frames: Vec<Vec<(f64, f64)>> = values
            .split(';')
            .map(|frame| {
                frame
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect()
            })
            .collect();
        assert!(frames.len() >= 40);
        // 400 px per metre: a role change would move a foot by the step length (0.5 m, 200 px)
        // in one frame; a real foot moves at most about 4 m/s × 1/40 s = 0.1 m
        let steps: Vec<f64> = (0..frames.len())
            .map(|k| {
                let (a, b) = (&frames[k], &frames[(k + 1) % frames.len()]);
                a.iter()
                    .zip(b)
                    .map(|(a, b)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt())
                    .fold(0.0, f64::max)
            })
            .collect();
        let (k, jump) =
            steps
                .iter()
                .enumerate()
                .fold((0, 0.0f64), |m, (k, &j)| if j > m.1 { (k, j) } else { m });
        assert!(
            jump < 100.0,
            "a leg's line jumps {jump:.0} px between frames {k} and {}",
            k + 1
        );
    }
    // the ground scrolls (a moving camera, not a treadmill)
    assert!(
        svg.contains("animateTransform"),
        "the ground ticks do not move"
    );
}

#[test]
fn the_output_page_shows_the_gait_in_a_browser() {
    let Some(browser) = browser() else {
        eprintln!("skipped: no Chromium installed (set BIPED_BROWSER to run this test)");
        return;
    };
    let dir = output();
    let page = dir.join("index.html");

    // every <img> decoded by the browser (the page's script counts them after load)
    let dom = headless(&browser, &["--dump-dom"], &page);
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert!(
        dom.contains(r#"data-images="6/6""#),
        "not every picture loaded: {}",
        &dom[..dom.len().min(400)]
    );
    assert!(dom.contains("optimal and verified"), "status missing");
    assert!(
        dom.contains("644.") || dom.contains("cost"),
        "summary missing"
    );

    // the screenshot: badge, legs, plots
    let shot = dir.join("shot.png");
    let out = headless(
        &browser,
        &[&format!("--screenshot={}", shot.display())],
        &page,
    );
    assert!(
        shot.is_file(),
        "no screenshot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&shot).unwrap().to_rgb8();
    let top_left = [0.0, 0.0, 0.5, 0.6];
    // the green "verified" badge near the top
    assert!(
        count(&img, [0.0, 0.0, 0.3, 0.06], [0x2a, 0x7d, 0x2e]) > 200,
        "no verified badge"
    );
    // both legs, in their colours, in the animation (blue leg A, red leg B), and the torso
    assert!(
        count(&img, top_left, [31, 119, 180]) > 300,
        "leg A not drawn"
    );
    assert!(
        count(&img, top_left, [214, 39, 40]) > 300,
        "leg B not drawn"
    );
    assert!(count(&img, top_left, [40, 40, 40]) > 100, "torso not drawn");
    // the page is not blank below the fold either: the filmstrip draws lines there
    let ink = count(&img, [0.0, 0.5, 1.0, 1.0], [255, 255, 255]);
    let below = (img.width() as f64 * img.height() as f64 * 0.5) as usize;
    assert!(ink < below * 97 / 100, "the lower half is blank");
}
