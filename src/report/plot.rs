//! A minimal SVG line chart (hand-written: the plots are simple and this keeps
//! the build light). Axes with "nice" ticks, several series, point markers.

use std::fmt::Write;

use crate::contact::Branch;
use crate::curve::Curve;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A polyline.
    Line,
    /// Circles at the points.
    Markers,
    /// A dashed polyline.
    Dashed,
}

/// One series of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// CSS colour.
    pub color: String,
    /// Drawing style.
    pub style: Style,
}

/// A chart in one panel.
#[derive(Debug, Clone, Default)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Series, drawn in order.
    pub series: Vec<Series>,
}

const W: f64 = 720.0;
const H: f64 = 440.0;
const ML: f64 = 80.0;
const MR: f64 = 150.0;
const MT: f64 = 40.0;
const MB: f64 = 55.0;

/// Ticks at 1, 2 or 5 × 10^k covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 7.0)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - pad, hi + pad)
}

impl Chart {
    /// Renders the chart as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" viewBox=\"0 0 {W} {H}\" font-family=\"sans-serif\" font-size=\"12\">\n"
        );
        s.push_str("<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
        self.draw(&mut s, 0.0);
        s.push_str("</svg>\n");
        s
    }

    /// Draws the chart into `s` with a vertical offset (for stacked panels).
    pub fn draw(&self, s: &mut String, y0: f64) {
        let (x_lo, x_hi) = range(
            self.series
                .iter()
                .flat_map(|r| r.points.iter().map(|p| p.0)),
        );
        let (y_lo, y_hi) = range(
            self.series
                .iter()
                .flat_map(|r| r.points.iter().map(|p| p.1)),
        );
        let px = |x: f64| ML + (x - x_lo) / (x_hi - x_lo) * (W - ML - MR);
        let py = |y: f64| y0 + H - MB - (y - y_lo) / (y_hi - y_lo) * (H - MT - MB);
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" font-size=\"14\" text-anchor=\"middle\">{}</text>",
            (ML + W - MR) / 2.0,
            y0 + 22.0,
            esc(&self.title)
        );
        let _ = writeln!(
            s,
            "<rect x=\"{ML}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>",
            y0 + MT,
            W - ML - MR,
            H - MT - MB
        );
        for t in ticks(x_lo, x_hi) {
            let x = px(t);
            let _ = writeln!(
                s,
                "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/><text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                y0 + MT,
                y0 + H - MB,
                y0 + H - MB + 16.0,
                fmt_tick(t)
            );
        }
        for t in ticks(y_lo, y_hi) {
            let y = py(t);
            let _ = writeln!(
                s,
                "<line x1=\"{ML}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                W - MR,
                ML - 6.0,
                y + 4.0,
                fmt_tick(t)
            );
        }
        if y_lo < 0.0 && y_hi > 0.0 {
            let _ = writeln!(
                s,
                "<line x1=\"{ML}\" y1=\"{0:.1}\" x2=\"{1:.1}\" y2=\"{0:.1}\" stroke=\"#888\"/>",
                py(0.0),
                W - MR
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            (ML + W - MR) / 2.0,
            y0 + H - 12.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            s,
            "<text transform=\"translate(18,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            y0 + (MT + H - MB) / 2.0,
            esc(&self.y_label)
        );
        let mut legend: Vec<(&str, &str, Style)> = Vec::new();
        for r in &self.series {
            match r.style {
                Style::Line | Style::Dashed => {
                    let pts: Vec<String> = r
                        .points
                        .iter()
                        .map(|&(x, y)| format!("{:.2},{:.2}", px(x), py(y)))
                        .collect();
                    let dash = if r.style == Style::Dashed {
                        " stroke-dasharray=\"6,4\""
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        s,
                        "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\"{dash} points=\"{}\"/>",
                        r.color,
                        pts.join(" ")
                    );
                }
                Style::Markers => {
                    for &(x, y) in &r.points {
                        let _ = writeln!(
                            s,
                            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"4\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\"/>",
                            px(x),
                            py(y),
                            r.color
                        );
                    }
                }
            }
            if !legend.iter().any(|l| l.0 == r.name) {
                legend.push((&r.name, &r.color, r.style));
            }
        }
        for (k, (name, color, style)) in legend.iter().enumerate() {
            let y = y0 + MT + 14.0 + 18.0 * k as f64;
            let x = W - MR + 12.0;
            match style {
                Style::Markers => {
                    let _ = write!(
                        s,
                        "<circle cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"none\" stroke=\"{color}\"/>",
                        x + 10.0,
                        y - 4.0
                    );
                }
                _ => {
                    let _ = write!(
                        s,
                        "<line x1=\"{x}\" y1=\"{0}\" x2=\"{1}\" y2=\"{0}\" stroke=\"{color}\" stroke-width=\"2\"/>",
                        y - 4.0,
                        x + 20.0
                    );
                }
            }
            let _ = writeln!(s, "<text x=\"{}\" y=\"{y}\">{}</text>", x + 26.0, esc(name));
        }
    }
}

/// Stacks charts vertically into one SVG (e.g. a curve and its difference panel).
pub fn stack_svg(charts: &[Chart]) -> String {
    let total = H * charts.len() as f64;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{total}\" viewBox=\"0 0 {W} {total}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for (k, c) in charts.iter().enumerate() {
        c.draw(&mut s, H * k as f64);
    }
    s.push_str("</svg>\n");
    s
}

fn fmt_tick(t: f64) -> String {
    if t == 0.0 {
        "0".into()
    } else if t.abs() >= 1e-2 && t.abs() < 1e4 {
        format!("{}", (t * 1e6).round() / 1e6)
    } else {
        format!("{t:.1e}")
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Colour of a branch.
pub fn branch_color(b: Option<Branch>) -> &'static str {
    match b {
        Some(Branch::Loading) => "#1f77b4",
        Some(Branch::Unloading) => "#d62728",
        Some(Branch::Reloading) => "#2ca02c",
        Some(Branch::Adhesive) => "#9467bd",
        Some(Branch::Separated) | None => "#7f7f7f",
    }
}

/// Force (mN) against overlap (µm), one coloured run per branch, with key points
/// (peak force, zero crossings, pull-off) marked.
pub fn force_overlap_chart(title: &str, curve: &Curve) -> Chart {
    let mut series: Vec<Series> = Vec::new();
    let mut current: Option<Series> = None;
    let pts: Vec<_> = curve
        .points
        .iter()
        .filter(|p| p.overlap_m > 0.0 || p.force_n != 0.0)
        .collect();
    for p in &pts {
        let name = p
            .branch
            .map(|b| b.as_str().to_string())
            .unwrap_or_else(|| curve.producer.clone());
        let xy = (p.overlap_m * 1e6, p.force_n * 1e3);
        match current.as_mut() {
            Some(s) if s.name == name => s.points.push(xy),
            _ => {
                let last = current.as_ref().and_then(|s| s.points.last().copied());
                if let Some(s) = current.take() {
                    series.push(s);
                }
                let mut points = last.into_iter().collect::<Vec<_>>();
                points.push(xy);
                current = Some(Series {
                    name,
                    points,
                    color: branch_color(p.branch).into(),
                    style: Style::Line,
                });
            }
        }
    }
    series.extend(current);
    let mut keys = Vec::new();
    if let Some(max) = pts.iter().max_by(|a, b| a.force_n.total_cmp(&b.force_n)) {
        keys.push((max.overlap_m * 1e6, max.force_n * 1e3));
    }
    if let Some(min) = pts
        .iter()
        .min_by(|a, b| a.force_n.total_cmp(&b.force_n))
        .filter(|m| m.force_n < 0.0)
    {
        keys.push((min.overlap_m * 1e6, min.force_n * 1e3));
    }
    for w in pts.windows(2) {
        if w[0].force_n > 0.0 && w[1].force_n <= 0.0 && w[1].overlap_m > 0.0 {
            keys.push((w[1].overlap_m * 1e6, 0.0));
        }
    }
    if !keys.is_empty() {
        series.push(Series {
            name: "key points".into(),
            points: keys,
            color: "black".into(),
            style: Style::Markers,
        });
    }
    Chart {
        title: title.into(),
        x_label: "overlap δ [µm]".into(),
        y_label: "normal force F [mN] (> 0 repulsive)".into(),
        series,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers_inside_the_range() {
        assert_eq!(ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(-0.013, 0.047);
        assert!(t.iter().all(|v| (-0.013..=0.047).contains(v)));
        assert!(t.contains(&0.0));
    }
}
