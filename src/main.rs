//! The `relight` command line: a thin layer over the library. `anyhow` lives only here.

use anyhow::Result;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use relight::basis::Layout;
use relight::sh::Window;
use relight::{io, render_direct, BasisSet, Lighting, Plan, Precision, Rig, Scene};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

mod commands;

#[derive(Parser)]
#[command(
    name = "relight",
    version,
    about = "Render a basis once, relight it instantly: light is linear."
)]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render the basis of a scene: one image per term, into a multi-layer EXR.
    Render {
        scene: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        /// Override [render] spp.
        #[arg(long, value_parser = checked(relight::scene::check_spp))]
        spp: Option<u32>,
        /// Override [render] sh_order (no effect without an [environment]).
        #[arg(long, value_parser = checked(relight::scene::check_sh_order))]
        sh_order: Option<u32>,
        /// Store the basis as half floats (f16) instead of f32.
        #[arg(long)]
        f16: bool,
        /// Pick spp and SH order for a target error: draft (10%), preview (3%), final (1%)
        /// relative RMSE, from a measured trade (a quick pilot unless --trade is given).
        #[arg(long, value_enum, group = "target", conflicts_with_all = ["spp", "sh_order"])]
        quality: Option<relight::trade::Quality>,
        /// Pick spp and SH order for this relative RMSE (0 < e < 1), like --quality.
        #[arg(long, group = "target", conflicts_with_all = ["spp", "sh_order"],
              value_parser = checked(relight::trade::check_target_error))]
        target_error: Option<f64>,
        /// A trade.csv written by `relight trade` for --quality / --target-error to pick from.
        #[arg(long, requires = "target")]
        trade: Option<PathBuf>,
        /// single: one part, channels <layer>.R/G/B (every compositor); multipart: one part
        /// per layer (reads a subset of terms faster).
        #[arg(long, value_enum, default_value_t = Layout::Single)]
        layout: Layout,
    },
    /// Measure the speed/accuracy trade of a scene's knobs (spp, SH order, precision, rank)
    /// against a high-spp reference; write trade.csv, trade.png and trade.md.
    Trade {
        scene: PathBuf,
        #[arg(short, long, default_value = "trade")]
        output: PathBuf,
        /// Seeds averaged for every stochastic row.
        #[arg(long, default_value_t = 4)]
        seeds: u32,
        /// spp of each of the two reference renders (at least 4 × --max-spp).
        #[arg(long, default_value_t = 4096)]
        reference_spp: u32,
        /// The largest spp measured (powers of two from 1).
        #[arg(long, default_value_t = 1024)]
        max_spp: u32,
        /// The largest SH order measured (scenes with an [environment]).
        #[arg(long, default_value_t = 10)]
        max_order: u32,
        /// Resolution scale in (0, 1]: the trade renders many images.
        #[arg(long, default_value_t = 1.0)]
        scale: f64,
    },
    /// Relight a basis with the scene's lighting, changed by an optional lighting file.
    Apply {
        basis: PathBuf,
        lighting: Option<PathBuf>,
        #[arg(short, long)]
        output: PathBuf,
        /// Exposure in stops, applied to PNG output only.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        exposure: f32,
    },
    /// Render one lighting configuration directly (no basis), for validation.
    Direct {
        scene: PathBuf,
        lighting: Option<PathBuf>,
        #[arg(short, long)]
        output: PathBuf,
        /// Override [render] spp.
        #[arg(long, value_parser = checked(relight::scene::check_spp))]
        spp: Option<u32>,
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        exposure: f32,
    },
    /// Print the plan of a scene file or the contents of a basis file.
    Info { file: PathBuf },
    /// Compress a basis to fewer component images (truncated SVD): relights read r images.
    #[command(group(clap::ArgGroup::new("how").required(true).args(["rank", "max_error"])))]
    Compress {
        basis: PathBuf,
        /// Keep exactly this many components (1 ≤ r ≤ the number of terms).
        #[arg(long)]
        rank: Option<usize>,
        /// Keep the fewest components whose relative Frobenius truncation error is at most this
        /// (0 < e < 1).
        #[arg(long, allow_negative_numbers = true)]
        max_error: Option<f64>,
        #[arg(short, long)]
        output: PathBuf,
        /// Store the components as half floats (f16) instead of f32.
        #[arg(long)]
        f16: bool,
        /// single: one part, channels <layer>.R/G/B; multipart: one part per layer.
        #[arg(long, value_enum, default_value_t = Layout::Single)]
        layout: Layout,
    },
    /// Relight a basis for every frame of a sweep (a light fading, a colour ramp, an
    /// environment turntable), writing numbered frames into a folder.
    Sweep {
        basis: PathBuf,
        sweep: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        /// Relight from half floats (half the bytes per frame).
        #[arg(long)]
        f16: bool,
    },
    /// Spherical harmonics of an environment map: print its coefficients as lighting-file TOML.
    Sh {
        #[command(subcommand)]
        command: ShCommand,
    },
    /// Render the built-in demo scene (no input files) and relight it a few ways.
    Demo {
        #[arg(short, long, default_value = "demo-out")]
        output: PathBuf,
    },
}

#[derive(Subcommand)]
enum ShCommand {
    /// Project a lat-long map (EXR or .hdr) onto SH bands 0..=L; print `[environment] sh = …`.
    Project {
        map: PathBuf,
        #[arg(long, value_parser = checked(relight::scene::check_sh_order))]
        order: u32,
        /// Ringing window applied to the coefficients.
        #[arg(long, value_enum, default_value_t = Window::None)]
        window: Window,
        /// Also write the map reconstructed from the coefficients (the truncation) as EXR.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: clap's own output, on stdout.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("error: {}", usage_error(&e));
            return ExitCode::from(2);
        }
    };
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("error: cannot set up {n} threads: {e}");
            return ExitCode::FAILURE;
        }
    }
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", relight::error::one_line(&format!("{e:#}")));
            ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Render {
            scene,
            output,
            spp,
            sh_order,
            f16,
            quality,
            target_error,
            trade,
            layout,
        } => commands::render::run(
            &mut Scene::load(&scene)?,
            &commands::render::RenderArgs {
                output: &output,
                spp,
                sh_order,
                precision: precision(f16),
                target: quality.map(|q| q.target_error()).or(target_error),
                trade: trade.as_deref(),
                layout,
            },
            &Bar::new("render"),
        ),
        Command::Trade {
            scene,
            output,
            seeds,
            reference_spp,
            max_spp,
            max_order,
            scale,
        } => commands::trade::run(
            &scene,
            &output,
            &relight::trade::TradeOptions {
                seeds,
                reference_spp,
                max_spp,
                max_order,
                scale,
            },
        ),
        Command::Apply {
            basis,
            lighting,
            output,
            exposure,
        } => apply(&basis, lighting.as_deref(), &output, exposure),
        Command::Direct {
            scene,
            lighting,
            output,
            spp,
            exposure,
        } => direct(&scene, lighting.as_deref(), &output, spp, exposure),
        Command::Info { file } => commands::info::info(&file),
        Command::Sweep {
            basis,
            sweep,
            output,
            f16,
        } => sweep_frames(&basis, &sweep, &output, precision(f16)),
        Command::Compress {
            basis,
            rank,
            max_error,
            output,
            f16,
            layout,
        } => {
            let rank = match (rank, max_error) {
                (Some(r), _) => relight::basis::Rank::Fixed(r),
                (None, e) => relight::basis::Rank::MaxError(e.expect("clap requires one")),
            };
            commands::compress::compress(&basis, rank, &output, precision(f16), layout)
        }
        Command::Sh {
            command:
                ShCommand::Project {
                    map,
                    order,
                    window,
                    output,
                },
        } => sh_project(&map, order, window, output.as_deref()),
        Command::Demo { output } => demo(&output),
    }
}

fn precision(f16: bool) -> Precision {
    if f16 {
        Precision::F16
    } else {
        Precision::F32
    }
}

/// A clap value parser from a library check: parse, then check (the check is written once, in
/// the library; clap names the option in the message).
fn checked<T>(
    check: fn(T) -> std::result::Result<T, String>,
) -> impl Fn(&str) -> std::result::Result<T, String> + Clone + Send + Sync + 'static
where
    T: std::str::FromStr + 'static,
    T::Err: std::fmt::Display,
{
    move |text: &str| text.parse::<T>().map_err(|e| e.to_string()).and_then(check)
}

fn apply(basis: &Path, lighting: Option<&Path>, output: &Path, exposure: f32) -> Result<()> {
    io::OutputFormat::from_path(output)?;
    let basis = BasisSet::load(basis)?;
    let rig = lit_rig(&basis.rig, lighting)?;
    let image = basis.relight_rig(&rig)?;
    io::save_image(&image, output, exposure)?;
    println!("wrote {}", output.display());
    Ok(())
}

fn direct(
    scene: &Path,
    lighting: Option<&Path>,
    output: &Path,
    spp: Option<u32>,
    exposure: f32,
) -> Result<()> {
    io::OutputFormat::from_path(output)?;
    let mut scene = Scene::load(scene)?;
    if let Some(spp) = spp {
        scene.render.spp = spp;
    }
    let plan = Plan::new(&scene);
    let rig = lit_rig(&scene.rig(), lighting)?;
    let image = render_direct(&scene, &plan, &rig, &Bar::new("direct"))?;
    io::save_image(&image, output, exposure)?;
    println!("wrote {}", output.display());
    Ok(())
}

fn demo(output: &Path) -> Result<()> {
    let start = Instant::now();
    let report = relight::demo::run(output, &Bar::new("demo"))?;
    println!("terms: {}", report.terms.join(", "));
    for f in &report.files {
        println!("wrote {}", f.display());
    }
    println!(
        "basis render {:.2} s; {} relights {:.2} ms in total; demo {:.2} s",
        report.render_time.as_secs_f64(),
        relight::demo::LIGHTINGS.len(),
        report.relight_time.as_secs_f64() * 1e3,
        start.elapsed().as_secs_f64()
    );
    println!("contact_sheet.png shows the basis images in the order of the terms above.");
    Ok(())
}

fn sweep_frames(basis: &Path, sweep: &Path, dir: &Path, precision: Precision) -> Result<()> {
    let file = relight::scene::SweepFile::load(sweep)?;
    let basis = BasisSet::load(basis)?;
    let relighter = relight::Relighter::new(&basis, precision)?;
    let written =
        relight::relight::write_frames(&relighter, &basis.rig, &file, dir, &Bar::new("sweep"))
            .map_err(|e| anyhow::anyhow!("{}: {e}", sweep.display()))?;
    let frames = written.files.len() as f64;
    println!(
        "wrote {frames} frames to {}: {:.1} frames/s with file writing, {:.0} frames/s relighting alone ({:?})",
        dir.display(),
        frames / written.total.as_secs_f64(),
        frames / written.relighting.as_secs_f64(),
        written.precision
    );
    Ok(())
}

fn sh_project(path: &Path, order: u32, window: Window, output: Option<&Path>) -> Result<()> {
    let map = relight::environment::load_map(path)?;
    let sh = relight::sh::ShRgb::project(&map, order as usize).windowed(window);
    let comment = format!(
        "SH order {order} of {} ({}×{}), index l² + l + m",
        path.display(),
        map.width,
        map.height
    );
    print!("{}", relight::scene::sh_lighting_toml(&sh, &comment));
    if let Some(out) = output {
        relight::environment::save_map(&sh.reconstruct(map.width, map.height), out)?;
        eprintln!("wrote {} (the map as the truncated series)", out.display());
    }
    Ok(())
}

/// clap's message for bad arguments as one line: what is wrong and the accepted values,
/// without the usage block and the pointer to --help.
fn usage_error(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("Usage:") && !l.starts_with("For more information")
        })
        .map(|l| l.strip_prefix("error: ").unwrap_or(l))
        .collect();
    let joined = lines.join(" ");
    let joined = joined.replace("[possible values: ", "(possible values: ");
    match joined.strip_suffix(']') {
        Some(head) if joined.contains("(possible values: ") => format!("{head})"),
        _ => joined,
    }
}

fn lit_rig(rig: &Rig, lighting: Option<&Path>) -> Result<Rig> {
    match lighting {
        Some(path) => Ok(Lighting::load(path)?.apply(rig)?),
        None => Ok(rig.clone()),
    }
}

/// A progress bar on stderr; indicatif draws nothing when stderr is not a terminal.
struct Bar(ProgressBar);

impl Bar {
    fn new(what: &str) -> Self {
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

impl relight::Progress for Bar {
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
