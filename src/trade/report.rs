//! `trade.csv` and the printed table.

use super::{ErrorMetrics, Knob, Trade, TradeRow};
use crate::error::Result;
use crate::io::write_atomic;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// The columns of `trade.csv`, in order. Times in seconds, sizes in bytes; `sh_order` and
/// `versus_full` are empty where they do not apply.
pub const CSV_HEADER: &str = "knob,value,spp,sh_order,seeds,render_s,relight_s,basis_bytes,relative_rmse,max_abs_error,p99_relative_error,smooth_relative_rmse,versus_full";

/// Writes the rows of `trade` as CSV (atomically: a failed write leaves no partial file).
pub fn write_csv(trade: &Trade, path: &Path) -> Result<()> {
    let mut text = String::from(CSV_HEADER);
    text.push('\n');
    for r in &trade.rows {
        let opt = |v: Option<String>| v.unwrap_or_default();
        writeln!(
            text,
            "{},{},{},{},{},{:.6e},{:.6e},{},{:.6e},{:.6e},{:.6e},{:.6e},{}",
            r.knob.name(),
            r.value,
            r.spp,
            opt(r.sh_order.map(|l| l.to_string())),
            r.seeds,
            r.render_seconds,
            r.relight_seconds,
            r.basis_bytes,
            r.error.relative_rmse,
            r.error.max_abs,
            r.error.p99_relative,
            r.smooth_relative_rmse,
            opt(r.versus_full.map(|v| format!("{v:.6e}"))),
        )
        .expect("writing to a String");
    }
    write_atomic(path, |w| {
        w.write_all(text.as_bytes())
            .map_err(|e| crate::Error::file(path, format!("cannot write: {e}")))
    })
}

/// Reads the rows of a `trade.csv` back (for `render --trade`). Every malformed line is an
/// error naming the file and line.
pub fn read_csv(path: &Path) -> Result<Vec<TradeRow>> {
    let text = crate::io::read_text(path, "trade table")?;
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, header)) if header.trim() == CSV_HEADER => {}
        _ => {
            return Err(crate::Error::file(
                path,
                "line 1: not a trade.csv (its header differs from `relight trade`'s)",
            ))
        }
    }
    lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, line)| {
            parse_row(line).ok_or_else(|| {
                crate::Error::file(path, format!("line {}: malformed row '{line}'", i + 1))
            })
        })
        .collect()
}

fn parse_row(line: &str) -> Option<TradeRow> {
    let f: Vec<&str> = line.split(',').collect();
    if f.len() != CSV_HEADER.split(',').count() {
        return None;
    }
    let num = |i: usize| f[i].parse::<f64>().ok();
    // An empty field is `None`; a non-empty one must parse.
    fn optional<T: std::str::FromStr>(field: &str) -> Option<Option<T>> {
        match field {
            "" => Some(None),
            v => v.parse().ok().map(Some),
        }
    }
    Some(TradeRow {
        knob: Knob::parse(f[0])?,
        value: f[1].to_string(),
        spp: f[2].parse().ok()?,
        sh_order: optional(f[3])?,
        seeds: f[4].parse().ok()?,
        render_seconds: num(5)?,
        relight_seconds: num(6)?,
        basis_bytes: f[7].parse().ok()?,
        error: ErrorMetrics {
            relative_rmse: num(8)?,
            max_abs: num(9)?,
            p99_relative: num(10)?,
        },
        smooth_relative_rmse: num(11)?,
        versus_full: optional(f[12])?,
    })
}

/// The trade as a Markdown table, with the reference, the seeds and the fitted slopes above it.
pub fn table(trade: &Trade) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} at {}×{}; reference: mean of 2 direct renders of {} spp (its own relative RMSE {:.2e}, smooth pixels {:.2e}); stochastic rows pool {} seeds.",
        trade.scene, trade.width, trade.height, trade.reference_spp, trade.reference_error, trade.smooth_reference_error, trade.seeds
    );
    let _ = writeln!(t);
    let _ = writeln!(t, "| knob | value | seeds | render | relight | basis | rel. RMSE | max abs | p99 rel | smooth RMSE | vs full |");
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &trade.rows {
        let _ = writeln!(t, "{}", row(r));
    }
    if !trade.slopes.is_empty() {
        let _ = writeln!(t);
        for s in &trade.slopes {
            let _ = writeln!(
                t,
                "convergence, {} on {} pixels: error ∝ spp^{:.2} (fitted over spp {}–{})",
                s.knob.name(),
                s.pixels,
                s.slope,
                s.fitted.0,
                s.fitted.1
            );
        }
    }
    t
}

fn row(r: &TradeRow) -> String {
    let seconds = |s: f64| match s {
        0.0 => "–".to_string(),
        s if s < 1e-3 => format!("{:.1} µs", s * 1e6),
        s if s < 1.0 => format!("{:.2} ms", s * 1e3),
        s => format!("{s:.2} s"),
    };
    let bytes = match r.basis_bytes {
        0 => "–".to_string(),
        b => format!("{:.2} MiB", b as f64 / (1024.0 * 1024.0)),
    };
    format!(
        "| {} | {} | {} | {} | {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {} |",
        r.knob.name(),
        r.value,
        r.seeds,
        seconds(r.render_seconds),
        seconds(r.relight_seconds),
        bytes,
        r.error.relative_rmse,
        r.error.max_abs,
        r.error.p99_relative,
        r.smooth_relative_rmse,
        r.versus_full
            .map_or("–".to_string(), |v| format!("{v:.2e}")),
    )
}
