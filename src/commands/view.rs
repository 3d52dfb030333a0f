//! `relight view`: the browser mixer.

use anyhow::Result;
use clap::Args;
use relight::view::{Server, Viewer};
use relight::BasisSet;
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// `relight view`.
#[derive(Args)]
pub struct ViewArgs {
    pub basis: PathBuf,
    /// The port to listen on (0: any free port).
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// Listen on this address instead of 127.0.0.1: the mixer is then open to whoever reaches
    /// the address (a warning says so).
    #[arg(long)]
    pub host: Option<IpAddr>,
    /// A folder of .exr/.hdr environment maps the page offers in place of the basis' own.
    #[arg(long)]
    pub maps: Option<PathBuf>,
    /// Open the page in the default browser.
    #[arg(long)]
    pub open: bool,
}

pub fn run(args: &ViewArgs) -> Result<()> {
    let basis = BasisSet::load(&args.basis)?;
    let viewer = Viewer::new(basis, args.maps.as_deref())?;
    let host = args.host.unwrap_or(IpAddr::V4(Ipv4Addr::LOCALHOST));
    if !host.is_loopback() {
        relight::io::warn(&format!(
            "listening on {host}, not loopback: anyone who reaches this address can use the mixer"
        ));
    }
    let server = Server::bind(viewer, host, args.port)?;
    println!(
        "relight view: {} ({} terms, {}×{}); Ctrl-C stops",
        server.url(),
        server.viewer().basis().terms.len(),
        server.viewer().basis().meta.width,
        server.viewer().basis().meta.height
    );
    if args.open {
        open_browser(server.url());
    }
    relight::io::stop_on_interrupt("relight view: stopped");
    server.run(&AtomicBool::new(false))?;
    Ok(())
}

/// Asks the desktop to open `url`; a failure is a warning (the URL is printed anyway).
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(opener).arg(url).spawn() {
        relight::io::warn(&format!(
            "cannot open a browser ({opener}: {e}); open {url}"
        ));
    }
}
