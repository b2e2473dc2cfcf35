//! Pictures of a gait for `biped walk`: line plots (joint angles, torques, ground reactions, the
//! phase portrait) as PNG and SVG with plotters, a stick-figure filmstrip of the walking motion
//! as in the paper's Figure 1 (PNG and SVG), and an animated SVG of the same figure.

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

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Chart,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.fill(&WHITE)?;
    let (x0, x1) = range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(&c.title, ("sans-serif", 24))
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
    for (k, s) in c.series.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                colour.stroke_width(2),
            ))?
            .label(&s.name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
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

fn draw_filmstrip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    frames: &[Frame],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.fill(&WHITE)?;
    let (x0, x1) = range(
        frames
            .iter()
            .flat_map(|f| f.lines.iter().flat_map(|l| l.0.iter().map(|p| p.0))),
    );
    let (_, y1) = range(
        frames
            .iter()
            .flat_map(|f| f.lines.iter().flat_map(|l| l.0.iter().map(|p| p.1))),
    );
    let (w, h) = area.dim_in_pixel();
    // Equal scales on both axes: the figure must not be distorted.
    let y_span = (x1 - x0) * (h as f64 - 80.0) / (w as f64 - 80.0);
    let y0 = -0.05 * y_span;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(x0..x1, y0..(y0 + y_span).max(y1))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(x0, 0.0), (x1, 0.0)],
        BLACK.stroke_width(2),
    ))?;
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

/// Writes `DIR/<file>.png` and `.svg`: all frames on one ground line.
pub fn write_filmstrip(
    dir: &Path,
    file: &str,
    title: &str,
    frames: &[Frame],
) -> Result<Vec<String>, String> {
    register_font();
    let size = (1400, 420);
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

/// An animated SVG (SMIL `<animate>` of each polyline's points), `period` seconds per loop.
/// Every frame must have the same number of lines with the same number of points.
pub fn animated_svg(frames: &[Frame], period: f64) -> String {
    let all = frames
        .iter()
        .flat_map(|f| f.lines.iter().flat_map(|l| l.0.iter()));
    let (x0, x1) = range(all.clone().map(|p| p.0));
    let (_, y1) = range(all.map(|p| p.1));
    let (y0, scale, margin) = (-0.05, 400.0, 20.0);
    let (w, h) = (
        (x1 - x0) * scale + 2.0 * margin,
        (y1 - y0) * scale + 2.0 * margin,
    );
    let px = |p: &(f64, f64)| {
        format!(
            "{:.1},{:.1}",
            margin + (p.0 - x0) * scale,
            h - margin - (p.1 - y0) * scale
        )
    };
    let mut s = String::new();
    writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}">"#
    )
    .unwrap();
    writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#).unwrap();
    let ground = h - margin + y0 * scale;
    writeln!(
        s,
        r#"<line x1="0" y1="{ground:.1}" x2="{w:.0}" y2="{ground:.1}" stroke="black" stroke-width="2"/>"#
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
