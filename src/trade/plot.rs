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

/// A series: its legend label, colour, points and, for labelled series, each point's value.
struct Series {
    label: &'static str,
    colour: RGBColor,
    points: Vec<(f64, f64)>,
    values: Option<Vec<String>>,
}

/// One panel: its title, the x-axis label, and its series.
struct Panel {
    title: &'static str,
    x_label: &'static str,
    series: Vec<Series>,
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
    let series = |knob: Knob, x: fn(&TradeRow) -> f64, label, colour, labelled: bool| {
        let rows: Vec<&TradeRow> = trade.rows.iter().filter(|r| r.knob == knob).collect();
        Series {
            label,
            colour,
            points: rows.iter().map(|r| (x(r), r.error.relative_rmse)).collect(),
            values: labelled.then(|| rows.iter().map(|r| r.value.clone()).collect()),
        }
    };
    let render = |r: &TradeRow| r.render_seconds;
    let relight = |r: &TradeRow| r.relight_seconds;
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    let mut panels = vec![Panel {
        title: "samples per pixel",
        x_label: "basis render time (s)",
        series: vec![
            series(Knob::Spp, render, "QMC (Sobol)", blue, true),
            series(Knob::SppRandom, render, "random", red, false),
            series(Knob::Direct, render, "direct re-render", BLACK, false),
            series(
                Knob::ViewRays,
                render,
                "view rays (at the scene's spp)",
                RGBColor(44, 160, 44),
                true,
            ),
        ],
        floor: trade.reference_error,
    }];
    // The view-rays knob runs only with an area light.
    panels[0].series.retain(|s| !s.points.is_empty());
    for (knob, title, x_label, x) in [
        (
            Knob::ShOrder,
            "SH order",
            "basis render time (s)",
            render as fn(&TradeRow) -> f64,
        ),
        (
            Knob::Precision,
            "basis precision",
            "relight time (s)",
            relight,
        ),
        (Knob::Rank, "compression rank", "relight time (s)", relight),
        (
            Knob::CubeSize,
            "wavelet cube size N",
            "basis render time (s)",
            render,
        ),
        (
            Knob::WaveletThreshold,
            "wavelet threshold",
            "relight time (s)",
            relight,
        ),
    ] {
        let s = series(knob, x, knob.name(), blue, true);
        if !s.points.is_empty() {
            panels.push(Panel {
                title,
                x_label,
                series: vec![s],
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

/// The chart of one panel: log-log in both axes.
type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// Draws one panel: axes about its data, the reference's floor, each series, the legend.
fn draw_panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    panel: &Panel,
) -> DrawResult<()> {
    let all = positive_points(panel);
    if all.is_empty() {
        return Ok(());
    }
    let xs = axis_range(&mut all.iter().map(|p| p.0));
    let ys = axis_range(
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
        .x_label_formatter(&log_label)
        .y_label_formatter(&log_label)
        .draw()?;
    if panel.floor > 0.0 {
        draw_floor(&mut chart, panel.floor, (x0, x1))?;
    }
    for series in &panel.series {
        draw_series(&mut chart, series)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// Every point of the panel that a log-log axis can show (finite, both coordinates positive).
fn positive_points(panel: &Panel) -> Vec<(f64, f64)> {
    panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .collect()
}

/// A log axis about `values`: 1.5× beyond them each way, and at least 1.3 decades, so that it
/// has a labelled tick in it.
fn axis_range(values: &mut dyn Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (lo, hi) = (lo / 1.5, hi * 1.5);
    let widen = (20f64.sqrt() / (hi / lo).sqrt()).max(1.0);
    (lo / widen)..(hi * widen)
}

/// The reference's own error: a grey line at `floor` across `x0 .. x1`.
fn draw_floor(chart: &mut Chart, floor: f64, (x0, x1): (f64, f64)) -> DrawResult<()> {
    let grey = RGBColor(150, 150, 150);
    chart
        .draw_series(LineSeries::new([(x0, floor), (x1, floor)], grey))?
        .label("reference's own error")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
    Ok(())
}

/// One series: its line and points (those a log axis can show), and each point's value for a
/// labelled series.
fn draw_series(chart: &mut Chart, series: &Series) -> DrawResult<()> {
    let colour = series.colour;
    let keep = |(x, y): &(f64, f64)| *x > 0.0 && *y > 0.0;
    let points: Vec<(f64, f64)> = series.points.iter().copied().filter(keep).collect();
    chart
        .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
        .label(series.label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    chart.draw_series(points.iter().map(|p| Circle::new(*p, 4, colour.filled())))?;
    if let Some(values) = &series.values {
        let labelled = series.points.iter().zip(values).filter(|(p, _)| keep(p));
        chart.draw_series(labelled.map(|(p, v)| {
            EmptyElement::at(*p) + Text::new(v.clone(), (6, 4), ("sans-serif", 14))
        }))?;
    }
    Ok(())
}

/// Labels a log axis at 1, 2 and 5 times each power of ten only, so that labels never crowd.
fn log_label(v: &f64) -> String {
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-3 * m)
    {
        format!("{v:.0e}")
    } else {
        String::new()
    }
}
