//! Line plots with optional confidence bands, as PNG or SVG (by file extension):
//! the fitness curve of a run and the per-condition curves of an experiment.

use crate::{font, RenderError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One line: (x, y, half-width of the band around y; 0 for none).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64, f64)>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Draws `series` into `path` (.png or .svg).
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), RenderError> {
    let size = (900, 560);
    match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => {
            draw(&SVGBackend::new(path, size).into_drawing_area(), title, x_label, y_label, series)
        }
        _ => draw(&BitMapBackend::new(path, size).into_drawing_area(), title, x_label, y_label, series),
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), RenderError> {
    let e = RenderError::draw;
    root.fill(&WHITE).map_err(e)?;
    // Points that are not finite are left out (a band that is not, drawn as
    // none): an infinite cost has no place on an axis, and plotters' key
    // points never end on an infinite range.
    let finite: Vec<Series> = series
        .iter()
        .map(|s| Series {
            name: s.name.clone(),
            points: s
                .points
                .iter()
                .filter(|(x, y, _)| x.is_finite() && y.is_finite())
                .map(|&(x, y, b)| (x, y, if b.is_finite() { b } else { 0.0 }))
                .collect(),
        })
        .collect();
    let series = &finite[..];
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y, b) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y - b);
        y1 = y1.max(y + b);
    }
    if x0 > x1 {
        return Err(RenderError::Empty);
    }
    if x1 - x0 < 1e-9 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1e-6);
    let (y0, y1) = ((y0 - pad).max(0.0_f64.min(y0)), y1 + pad);
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(22))
        .margin(14)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(font(14))
        .axis_desc_style(font(16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for (i, s) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        if s.points.iter().any(|p| p.2 > 0.0) {
            let upper = s.points.iter().map(|&(x, y, b)| (x, y + b));
            let lower = s.points.iter().rev().map(|&(x, y, b)| (x, y - b));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    upper.chain(lower).collect::<Vec<_>>(),
                    color.mix(0.18),
                )))
                .map_err(e)?;
        }
        chart
            .draw_series(LineSeries::new(s.points.iter().map(|&(x, y, _)| (x, y)), color.stroke_width(2)))
            .map_err(e)?
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(font(14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

#[cfg(test)]
mod finite_tests {
    use super::*;

    #[test]
    fn costs_that_are_not_finite_are_left_out_and_the_plot_ends() {
        let dir = std::env::temp_dir().join(format!("telecube-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("inf.png");
        let series = [Series {
            name: "costs".into(),
            points: vec![
                (0.0, 1.0, f64::INFINITY),
                (1.0, f64::INFINITY, 0.0),
                (2.0, f64::NAN, 0.0),
                (3.0, 2.0, 0.5),
            ],
        }];
        line_plot(&path, "t", "x", "y", &series).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 0);
        let none = [Series { name: "none".into(), points: vec![(0.0, f64::INFINITY, 0.0)] }];
        assert!(matches!(line_plot(&path, "t", "x", "y", &none), Err(RenderError::Empty)));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
