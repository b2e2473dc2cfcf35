//! Pictures of a gait for `biped walk`: line plots (joint angles, torques, ground reactions, the
//! phase portrait) as PNG and SVG with plotters, legends beside the data; a stick-figure
//! filmstrip of the walking motion as in the paper's Figure 1 (PNG and SVG, equal scales on both
//! axes); and the same figure animated (SVG and GIF), the camera following the robot over ground
//! ticks that scroll past, so the walk does not read as a treadmill.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// One curve: legend name and (x, y) points.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// A line chart to draw: title, axis labels, curves, and vertical markers (phase changes).
pub struct Chart {
    pub file: &'static str,
    pub title: String,
    pub x_label: &'static str,
    pub y_label: &'static str,
    pub series: Vec<Series>,
    pub markers: Vec<f64>,
}

/// A stick figure at one instant: polylines in metres (x forward, y up) and a colour per line.
pub struct Frame {
    pub lines: Vec<(Vec<(f64, f64)>, RGBColor)>,
}

const SIZE: (u32, u32) = (960, 600);

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans is bundled by the `dejavu` crate; registering it cannot fail.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn err(file: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", file.display())
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-9);
    (lo - pad, hi + pad)
}

/// Series colours (Tableau 10): distinct, and all dark enough to read on white (plotters'
/// Palette99 starts with a pale yellow).
const SERIES: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Width of the legend column right of a chart's data [px].
const LEGEND_WIDTH: u32 = 210;

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Chart,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.fill(&WHITE)?;
    let area = area.titled(&c.title, ("sans-serif", 24))?;
    let (w, _) = area.dim_in_pixel();
    // the legend gets a column of its own: it never covers a curve or a phase marker
    let (plot, legend) = area.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    let (x0, x1) = range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(c.x_label)
        .y_desc(c.y_label)
        .label_style(("sans-serif", 15))
        .draw()?;
    for &m in &c.markers {
        chart.draw_series(LineSeries::new(
            [(m, y0), (m, y1)],
            ShapeStyle::from(&BLACK.mix(0.4)).stroke_width(1),
        ))?;
    }
    let font = ("sans-serif", 15).into_font();
    for (k, s) in c.series.iter().enumerate() {
        let colour = SERIES[k % SERIES.len()].to_rgba();
        chart.draw_series(LineSeries::new(
            s.points.iter().copied(),
            colour.stroke_width(2),
        ))?;
        let y = 24 + 24 * k as i32;
        legend.draw(&PathElement::new([(8, y), (34, y)], colour.stroke_width(3)))?;
        legend.draw(&Text::new(s.name.clone(), (42, y - 8), font.clone()))?;
    }
    if !c.markers.is_empty() {
        let y = 24 + 24 * c.series.len() as i32 + 8;
        legend.draw(&PathElement::new(
            [(8, y), (34, y)],
            ShapeStyle::from(&BLACK.mix(0.4)).stroke_width(1),
        ))?;
        legend.draw(&Text::new("touch-down", (42, y - 8), font))?;
    }
    area.present()
}

/// Writes `DIR/<file>.png` and `DIR/<file>.svg` for each chart.
pub fn write_charts(dir: &Path, charts: &[Chart]) -> Result<Vec<String>, String> {
    register_font();
    let mut written = Vec::new();
    for c in charts {
        let png = dir.join(format!("{}.png", c.file));
        draw_chart(&BitMapBackend::new(&png, SIZE).into_drawing_area(), c)
            .map_err(|e| err(&png, e))?;
        let svg = dir.join(format!("{}.svg", c.file));
        draw_chart(&SVGBackend::new(&svg, SIZE).into_drawing_area(), c)
            .map_err(|e| err(&svg, e))?;
        written.extend([format!("{}.png", c.file), format!("{}.svg", c.file)]);
    }
    Ok(written)
}

/// Spacing of the ground ticks [m]: about 0.1 m, dividing `advance` (the ground's shift over an
/// animation loop) so that the loop is seamless.
pub fn tick_spacing(advance: f64) -> f64 {
    let n = (advance / 0.1).round().max(1.0);
    advance / n
}

/// Bounds of every point of every frame: (x0, x1, y1); the ground y = 0 is always inside.
fn bounds(frames: &[Frame]) -> (f64, f64, f64) {
    let all = frames
        .iter()
        .flat_map(|f| f.lines.iter().flat_map(|l| l.0.iter()));
    let (x0, x1) = range(all.clone().map(|p| p.0));
    let (_, y1) = range(all.map(|p| p.1));
    (x0, x1, y1.max(0.1))
}

/// Margins of the filmstrip's drawing [px]: left (the y labels), right, top, bottom (x labels).
const STRIP_MARGINS: (u32, u32, u32, u32) = (55, 15, 10, 45);

fn draw_filmstrip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    frames: &[Frame],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.fill(&WHITE)?;
    let area = area.titled(title, ("sans-serif", 22))?;
    let (w, h) = area.dim_in_pixel();
    let (ml, mr, mt, mb) = STRIP_MARGINS;
    let (pw, ph) = ((w - ml - mr) as f64, (h - mt - mb) as f64);
    let (x0, x1, y1) = bounds(frames);
    let ground = -0.06;
    // Equal scales on both axes (the figure must not be distorted): the smaller of the two
    // scales, the other range widened to fill its side.
    let scale = (pw / (x1 - x0)).min(ph / (y1 - ground));
    let (xc, yspan) = (0.5 * (x0 + x1), ph / scale);
    let (xa, xb) = (xc - 0.5 * pw / scale, xc + 0.5 * pw / scale);
    let mut chart = ChartBuilder::on(&area)
        .margin_left(0)
        .margin_top(mt)
        .margin_right(mr)
        .x_label_area_size(mb)
        .y_label_area_size(ml)
        .build_cartesian_2d(xa..xb, ground..ground + yspan)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(xa, 0.0), (xb, 0.0)],
        BLACK.stroke_width(2),
    ))?;
    let d = 0.1;
    let first = (xa / d).ceil() as i64;
    let last = (xb / d).floor() as i64;
    chart.draw_series((first..=last).map(|k| {
        let x = k as f64 * d;
        PathElement::new(
            [(x, 0.0), (x - 0.03, -0.04)],
            BLACK.mix(0.6).stroke_width(1),
        )
    }))?;
    for (k, f) in frames.iter().enumerate() {
        // Later frames darker, so the direction of motion reads at a glance.
        let alpha = 0.35 + 0.65 * k as f64 / (frames.len().max(2) - 1) as f64;
        for (line, colour) in &f.lines {
            chart.draw_series(LineSeries::new(
                line.iter().copied(),
                colour.mix(alpha).stroke_width(2),
            ))?;
        }
    }
    area.present()
}

/// Writes `DIR/<file>.png` and `.svg`: all frames on one ground line, sized to the figure so
/// that both axes have the same scale.
pub fn write_filmstrip(
    dir: &Path,
    file: &str,
    title: &str,
    frames: &[Frame],
) -> Result<Vec<String>, String> {
    register_font();
    let (x0, x1, y1) = bounds(frames);
    let (ml, mr, mt, mb) = STRIP_MARGINS;
    let width = 1600u32;
    let scale = (width - ml - mr) as f64 / (x1 - x0);
    let height = ((y1 + 0.06) * scale) as u32 + mt + mb + 40;
    let size = (width, height.clamp(200, 1600));
    let png = dir.join(format!("{file}.png"));
    draw_filmstrip(
        &BitMapBackend::new(&png, size).into_drawing_area(),
        title,
        frames,
    )
    .map_err(|e| err(&png, e))?;
    let svg = dir.join(format!("{file}.svg"));
    draw_filmstrip(
        &SVGBackend::new(&svg, size).into_drawing_area(),
        title,
        frames,
    )
    .map_err(|e| err(&svg, e))?;
    Ok(vec![format!("{file}.png"), format!("{file}.svg")])
}

/// The view of an animation: metres to pixels, the same scale on both axes.
struct Camera {
    x0: f64,
    scale: f64,
    margin: f64,
    w: f64,
    h: f64,
    y0: f64,
}

impl Camera {
    fn new(frames: &[Frame], scale: f64) -> Camera {
        let (x0, x1, y1) = bounds(frames);
        // room on both sides, so that the ground is seen scrolling past
        let (x0, x1) = (x0 - 0.3, x1 + 0.3);
        let (y0, margin) = (-0.08, 20.0);
        Camera {
            x0,
            scale,
            margin,
            w: (x1 - x0) * scale + 2.0 * margin,
            h: (y1 - y0) * scale + 2.0 * margin,
            y0,
        }
    }

    fn px(&self, p: (f64, f64)) -> (f64, f64) {
        (
            self.margin + (p.0 - self.x0) * self.scale,
            self.h - self.margin - (p.1 - self.y0) * self.scale,
        )
    }

    /// Ground ticks at time fraction `phase` ∈ [0, 1) of a loop in which the ground moves back
    /// by `advance` metres: segments in pixels.
    fn ticks(&self, advance: f64, phase: f64) -> Vec<[(f64, f64); 2]> {
        let d = tick_spacing(advance);
        let shift = (advance * phase).rem_euclid(d);
        let xa = self.x0 - self.margin / self.scale - d;
        let n = ((self.w / self.scale) / d).ceil() as usize + 2;
        (0..n)
            .map(|k| {
                let x = xa + k as f64 * d - shift;
                [self.px((x, 0.0)), self.px((x - 0.03, -0.04))]
            })
            .collect()
    }
}

/// An animated SVG (SMIL `<animate>` of each polyline's points), `period` seconds per loop, in
/// which the ground moves back by `advance` metres (the camera follows the robot). Every frame
/// must have the same number of lines with the same number of points, line k always the same
/// body part (its colour is taken from the first frame).
pub fn animated_svg(frames: &[Frame], period: f64, advance: f64) -> String {
    let cam = Camera::new(frames, 400.0);
    let (w, h) = (cam.w, cam.h);
    let px = |p: &(f64, f64)| {
        let (x, y) = cam.px(*p);
        format!("{x:.1},{y:.1}")
    };
    let mut s = String::new();
    writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}">"#
    )
    .unwrap();
    writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#).unwrap();
    let (_, ground) = cam.px((0.0, 0.0));
    writeln!(
        s,
        r#"<line x1="0" y1="{ground:.1}" x2="{w:.0}" y2="{ground:.1}" stroke="black" stroke-width="2"/>"#
    )
    .unwrap();
    // the ticks scroll back by one spacing per 1/n of the loop: seamless
    let d = tick_spacing(advance);
    let ticks: String = cam
        .ticks(advance, 0.0)
        .iter()
        .map(|[a, b]| format!("M{:.1},{:.1}L{:.1},{:.1}", a.0, a.1, b.0, b.1))
        .collect();
    writeln!(
        s,
        r#"<path d="{ticks}" stroke="gray" stroke-width="2"><animateTransform attributeName="transform" type="translate" from="0 0" to="{:.2} 0" dur="{:.4}s" repeatCount="indefinite"/></path>"#,
        -d * cam.scale,
        period * d / advance.max(1e-9)
    )
    .unwrap();
    let Some(first) = frames.first() else {
        s.push_str("</svg>\n");
        return s;
    };
    for (i, (_, colour)) in first.lines.iter().enumerate() {
        let points = |f: &Frame| f.lines[i].0.iter().map(&px).collect::<Vec<_>>().join(" ");
        let values: Vec<String> = frames.iter().map(points).collect();
        writeln!(
            s,
            r##"<polyline fill="none" stroke="#{:02x}{:02x}{:02x}" stroke-width="4" stroke-linejoin="round" points="{}"><animate attributeName="points" dur="{period:.3}s" repeatCount="indefinite" values="{}"/></polyline>"##,
            colour.0,
            colour.1,
            colour.2,
            values[0],
            values.join(";")
        )
        .unwrap();
    }
    s.push_str("</svg>\n");
    s
}

/// The same animation as an animated GIF (for viewers that do not play SVG animation): each
/// frame drawn by plotters, then mapped to a small fixed palette (the figure's colours).
pub fn animated_gif(frames: &[Frame], period: f64, advance: f64) -> Result<Vec<u8>, String> {
    let cam = Camera::new(frames, 200.0);
    let (w, h) = (cam.w.round() as u32, cam.h.round() as u32);
    let mut palette: Vec<RGBColor> = vec![WHITE, BLACK, RGBColor(128, 128, 128)];
    for (_, c) in frames.first().map(|f| f.lines.as_slice()).unwrap_or(&[]) {
        if !palette.contains(c) {
            palette.push(*c);
        }
    }
    // half tones of each colour on white, for the anti-aliased edges
    let base = palette.clone();
    for c in &base[1..] {
        palette.push(RGBColor(
            ((c.0 as u16 + 255) / 2) as u8,
            ((c.1 as u16 + 255) / 2) as u8,
            ((c.2 as u16 + 255) / 2) as u8,
        ));
    }
    let flat: Vec<u8> = palette.iter().flat_map(|c| [c.0, c.1, c.2]).collect();
    let mut out = Vec::new();
    {
        let mut enc =
            gif::Encoder::new(&mut out, w as u16, h as u16, &flat).map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        let delay = (100.0 * period / frames.len().max(1) as f64).round() as u16;
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        for (k, f) in frames.iter().enumerate() {
            {
                let area = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                let draw = || -> Result<(), DrawingAreaErrorKind<_>> {
                    area.fill(&WHITE)?;
                    let ip = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
                    let (_, g) = cam.px((0.0, 0.0));
                    area.draw(&PathElement::new(
                        [(0, g as i32), (w as i32, g as i32)],
                        BLACK.stroke_width(2),
                    ))?;
                    for [a, b] in cam.ticks(advance, k as f64 / frames.len() as f64) {
                        area.draw(&PathElement::new(
                            [ip(a), ip(b)],
                            RGBColor(128, 128, 128).stroke_width(2),
                        ))?;
                    }
                    for (line, colour) in &f.lines {
                        let pts: Vec<(i32, i32)> = line.iter().map(|p| ip(cam.px(*p))).collect();
                        area.draw(&PathElement::new(pts, colour.stroke_width(3)))?;
                    }
                    area.present()
                };
                draw().map_err(|e| e.to_string())?;
            }
            let indices: Vec<u8> = rgb
                .chunks_exact(3)
                .map(|p| {
                    let d = |c: &RGBColor| {
                        let e = |a: u8, b: u8| (a as i32 - b as i32).pow(2);
                        e(p[0], c.0) + e(p[1], c.1) + e(p[2], c.2)
                    };
                    (0..palette.len())
                        .min_by_key(|&i| d(&palette[i]))
                        .unwrap_or(0) as u8
                })
                .collect();
            let frame = gif::Frame {
                width: w as u16,
                height: h as u16,
                delay,
                buffer: std::borrow::Cow::Owned(indices),
                ..gif::Frame::default()
            };
            enc.write_frame(&frame).map_err(|e| e.to_string())?;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The points of every `<polyline>` in an SVG, in pixels.
    fn polylines(svg: &str) -> Vec<Vec<(f64, f64)>> {
        svg.split("<polyline")
            .skip(1)
            .map(|p| {
                let pts = p
                    .split("points=\"")
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap();
                pts.split_whitespace()
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect()
            })
            .collect()
    }

    fn square(x: f64) -> Frame {
        let pts = vec![(x, 0.2), (x + 0.5, 0.2), (x + 0.5, 0.7), (x, 0.7), (x, 0.2)];
        Frame {
            lines: vec![(pts, RGBColor(31, 119, 180))],
        }
    }

    #[test]
    fn filmstrip_and_animation_have_equal_scales() {
        let dir = std::env::temp_dir().join(format!("biped-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // a wide strip (the defect: x was stretched about 4× against y)
        let frames: Vec<Frame> = (0..6).map(|k| square(0.6 * k as f64)).collect();
        write_filmstrip(&dir, "strip", "squares", &frames).unwrap();
        let svg = std::fs::read_to_string(dir.join("strip.svg")).unwrap();
        let squares: Vec<_> = polylines(&svg)
            .into_iter()
            .filter(|p| p.len() == 5)
            .collect();
        assert_eq!(squares.len(), 6);
        for sq in &squares {
            let w = (sq[1].0 - sq[0].0).abs();
            let h = (sq[2].1 - sq[1].1).abs();
            assert!((w / h - 1.0).abs() < 0.02, "a square drawn {w} × {h} px");
        }
        let anim = animated_svg(&frames, 1.0, 1.0);
        let p = &polylines(&anim)[0];
        let (w, h) = ((p[1].0 - p[0].0).abs(), (p[2].1 - p[1].1).abs());
        assert!((w / h - 1.0).abs() < 0.02, "{w} × {h}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn ground_ticks_loop_seamlessly() {
        for advance in [1.0, 0.74, 0.05, 3.3] {
            let d = tick_spacing(advance);
            let n = advance / d;
            assert!((n - n.round()).abs() < 1e-9 && (0.05..=0.15).contains(&d) || advance < 0.1);
        }
    }

    #[test]
    fn gif_has_every_frame() {
        let frames: Vec<Frame> = (0..10).map(|k| square(0.05 * k as f64)).collect();
        let gif = animated_gif(&frames, 1.0, 1.0).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut dec = opts.read_info(gif.as_slice()).unwrap();
        let mut n = 0;
        while let Some(f) = dec.read_next_frame().unwrap() {
            assert_eq!(f.delay, 10);
            // the square's colour is in the frame
            assert!(f.buffer.contains(&3));
            n += 1;
        }
        assert_eq!(n, 10);
    }
}
