//! The trade plot: one log-log panel per knob, relative RMSE against the time that knob costs
//! (basis render time for spp and SH order, relight time for precision and rank).

use super::{Knob, Trade, TradeRow};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// The plot's size in pixels.
pub const PLOT_SIZE: (u32, u32) = (1200, 900);

/// DejaVu Sans (Bitstream Vera licence, `DejaVuSans-LICENSE.txt`), embedded so that plotting
/// needs no system fonts.
static FONT: &[u8] = include_bytes!("DejaVuSans.ttf");

/// One panel: its title, the x-axis label, and series of (label, colour, points).
struct Panel {
    title: &'static str,
    x_label: &'static str,
    series: Vec<(&'static str, RGBColor, Vec<(f64, f64)>)>,
    floor: f64,
}

/// Draws the panels of `trade` and writes them as a PNG to `path`.
pub fn plot(trade: &Trade, path: &Path) -> Result<()> {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The embedded font is a valid TrueType file, so registration cannot fail at run time
        // unless the file was replaced; then text is simply not drawn.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
    let panels = panels(trade);
    let (w, h) = PLOT_SIZE;
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    draw(&panels, &mut buffer, (w, h))
        .map_err(|e| Error::file(path, format!("cannot plot: {e}")))?;
    let image = ::image::RgbImage::from_raw(w, h, buffer).expect("buffer of w·h·3 bytes");
    write_atomic(path, |out| {
        image
            .write_to(out, ::image::ImageFormat::Png)
            .map_err(|e| Error::file(path, format!("cannot write PNG: {e}")))
    })
}

fn panels(trade: &Trade) -> Vec<Panel> {
    let points = |knob: Knob, x: fn(&TradeRow) -> f64| -> Vec<(f64, f64)> {
        trade
            .rows
            .iter()
            .filter(|r| r.knob == knob)
            .map(|r| (x(r), r.error.relative_rmse))
            .collect()
    };
    let render = |r: &TradeRow| r.render_seconds;
    let relight = |r: &TradeRow| r.relight_seconds;
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    let mut panels = vec![Panel {
        title: "samples per pixel",
        x_label: "basis render time (s)",
        series: vec![
            ("QMC (Sobol)", blue, points(Knob::Spp, render)),
            ("random", red, points(Knob::SppRandom, render)),
            ("direct re-render", BLACK, points(Knob::Direct, render)),
        ],
        floor: trade.reference_error,
    }];
    for (knob, title, x_label, x) in [
        (
            Knob::ShOrder,
            "SH order",
            "basis render time (s)",
            render as fn(&TradeRow) -> f64,
        ),
        (
            Knob::Precision,
            "basis precision (f32, f16)",
            "relight time (s)",
            relight,
        ),
        (Knob::Rank, "compression rank", "relight time (s)", relight),
    ] {
        let p = points(knob, x);
        if !p.is_empty() {
            panels.push(Panel {
                title,
                x_label,
                series: vec![(knob.name(), blue, p)],
                floor: trade.reference_error,
            });
        }
    }
    panels
}

type DrawResult<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn draw(panels: &[Panel], buffer: &mut [u8], size: (u32, u32)) -> DrawResult<()> {
    let root = BitMapBackend::with_buffer(buffer, size).into_drawing_area();
    root.fill(&WHITE)?;
    let columns = if panels.len() > 1 { 2 } else { 1 };
    let rows = panels.len().div_ceil(columns);
    let areas = root.split_evenly((rows, columns));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    root.present()?;
    Ok(())
}

fn draw_panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    panel: &Panel,
) -> DrawResult<()> {
    let all: Vec<(f64, f64)> = panel
        .series
        .iter()
        .flat_map(|s| s.2.iter().copied())
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .collect();
    if all.is_empty() {
        return Ok(());
    }
    let range = |values: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
        // At least 1.3 decades about the data, so that a log axis has a labelled tick in it.
        let (lo, hi) = (lo / 1.5, hi * 1.5);
        let widen = (20f64.sqrt() / (hi / lo).sqrt()).max(1.0);
        (lo / widen)..(hi * widen)
    };
    let xs = range(&mut all.iter().map(|p| p.0));
    let ys = range(
        &mut all
            .iter()
            .map(|p| p.1)
            .chain((panel.floor > 0.0).then_some(panel.floor)),
    );
    let (x0, x1) = (xs.start, xs.end);
    let mut chart = ChartBuilder::on(area)
        .caption(panel.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xs.log_scale(), ys.log_scale())?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label)
        .y_desc("relative RMSE vs reference")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    if panel.floor > 0.0 {
        let grey = RGBColor(150, 150, 150);
        chart
            .draw_series(LineSeries::new(
                [(x0, panel.floor), (x1, panel.floor)],
                grey,
            ))?
            .label("reference's own error")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
    }
    for (label, colour, points) in &panel.series {
        let colour = *colour;
        let points: Vec<(f64, f64)> = points
            .iter()
            .copied()
            .filter(|(x, y)| *x > 0.0 && *y > 0.0)
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
            .label(*label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart.draw_series(points.iter().map(|p| Circle::new(*p, 4, colour.filled())))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}
