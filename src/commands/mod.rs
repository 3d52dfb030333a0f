//! The subcommands, one file each (`relight.rs` holds the three that make images), and what
//! they share: the progress bar, the value-parser adapter, the precision flag.

pub mod compress;
pub mod demo;
pub mod info;
pub mod merge;
pub mod relight;
pub mod render;
pub mod sh;
pub mod trade;
pub mod view;

use ::relight::Precision;
use indicatif::{ProgressBar, ProgressStyle};

/// What `render` and `merge` say about the basis they wrote: `N terms, W×H, S spp`, and
/// `(n view rays each)` where there were more than one.
pub fn basis_summary(basis: &::relight::BasisSet) -> String {
    let view = match basis.meta.view_rays {
        1 => String::new(),
        n => format!(" ({n} view rays each)"),
    };
    format!(
        "{} terms, {}×{}, {} spp{view}",
        basis.terms.len(),
        basis.meta.width,
        basis.meta.height,
        basis.meta.spp
    )
}

/// `--f16` as a precision.
pub fn precision(f16: bool) -> Precision {
    if f16 {
        Precision::F16
    } else {
        Precision::F32
    }
}

/// A clap value parser from a library check: parse, then check (the check is written once, in
/// the library; clap names the option in the message).
pub fn checked<T>(
    check: fn(T) -> std::result::Result<T, String>,
) -> impl Fn(&str) -> std::result::Result<T, String> + Clone + Send + Sync + 'static
where
    T: std::str::FromStr + 'static,
    T::Err: std::fmt::Display,
{
    move |text: &str| text.parse::<T>().map_err(|e| e.to_string()).and_then(check)
}

/// A progress bar on stderr; indicatif draws nothing when stderr is not a terminal.
pub struct Bar(ProgressBar);

impl Bar {
    pub fn new(what: &str) -> Self {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:40}] {percent}% {elapsed_precise} eta {eta}",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        bar.set_prefix(what.to_string());
        Bar(bar)
    }
}

impl ::relight::Progress for Bar {
    fn start(&self, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, pixels: u64) {
        self.0.inc(pixels);
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}
