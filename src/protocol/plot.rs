//! Line plots of the bulk protocols: a thin adapter over [`crate::report::plot`],
//! the crate's one SVG chart writer (one colour per series, in order).

use crate::report::plot::{Chart, Series as ChartSeries, Style};

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
}

const COLORS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f",
];

/// An SVG document of the series with axis labels; non-finite points are dropped.
pub fn line_plot(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let series = series
        .iter()
        .enumerate()
        .map(|(k, s)| ChartSeries {
            name: s.label.clone(),
            points: s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect(),
            color: COLORS[k % COLORS.len()].into(),
            style: Style::Line,
        })
        .collect();
    Chart {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        series,
    }
    .to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drops_non_finite_points_and_names_every_series() {
        let s = [
            Series {
                label: "seed 1".into(),
                points: vec![(0.0, 0.0), (1.0, f64::NAN), (2.0, 4.0)],
            },
            Series {
                label: "seed 2".into(),
                points: vec![(0.0, 1.0), (2.0, 3.0)],
            },
        ];
        let svg = line_plot("t", "x", "y", &s);
        assert!(svg.contains("seed 1") && svg.contains("seed 2") && !svg.contains("NaN"));
        assert_eq!(svg.matches("<polyline").count(), 2);
    }
}
