//! The `relight` command line: a thin layer of clap argument structs over library calls, one
//! file per subcommand in `commands/`. `anyhow` lives only here.

use clap::{Parser, Subcommand};
use commands::compress::CompressArgs;
use commands::merge::MergeArgs;
use commands::relight::{ApplyArgs, DirectArgs, SweepArgs};
use commands::render::RenderArgs;
use commands::sh::ShCommand;
use commands::trade::TradeArgs;
use commands::view::ViewArgs;
use std::path::PathBuf;
use std::process::ExitCode;

mod commands;

#[derive(Parser)]
#[command(
    name = "relight",
    version,
    about = "Render a basis once, relight it instantly: light is linear."
)]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true, value_parser = commands::checked(relight::render::check_threads))]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render the basis of a scene: one image per term, into an OpenEXR file.
    Render(RenderArgs),
    /// Join the shards of a sharded render (`render --shard I/N`) into one basis.
    Merge(MergeArgs),
    /// Measure the speed/accuracy trade of a scene's knobs (spp, SH order, precision, rank)
    /// against a high-spp reference; write trade.csv, trade.png and trade.md.
    Trade(TradeArgs),
    /// Relight a basis with the scene's lighting, changed by an optional lighting file.
    Apply(ApplyArgs),
    /// Render one lighting configuration directly (no basis), for validation.
    Direct(DirectArgs),
    /// Print the plan of a scene file or the contents of a basis file.
    Info { file: PathBuf },
    /// Compress a basis to fewer component images (truncated SVD): relights read r images.
    Compress(CompressArgs),
    /// Relight a basis for every frame of a sweep (a light fading, a colour ramp, an
    /// environment turntable), writing numbered frames into a folder.
    Sweep(SweepArgs),
    /// Spherical harmonics of an environment map: print its coefficients as lighting-file TOML.
    Sh {
        #[command(subcommand)]
        command: ShCommand,
    },
    /// Relight a basis interactively: a local server and a mixer page in the browser.
    View(ViewArgs),
    /// Render the built-in demo scene (no input files) and relight it a few ways.
    Demo {
        #[arg(short, long, default_value = "demo-out")]
        output: PathBuf,
    },
}

fn main() -> ExitCode {
    // First: a binary built for another CPU would die on its first instruction this one lacks.
    relight::cpu::check();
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
    if let Err(e) = relight::io::remove_temporaries_on_interrupt() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("error: cannot set up {n} threads: {e}");
            return ExitCode::FAILURE;
        }
    }
    match run(&cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", relight::error::one_line(&format!("{e:#}")));
            ExitCode::FAILURE
        }
    }
}

fn run(command: &Command) -> anyhow::Result<()> {
    match command {
        Command::Render(args) => commands::render::run(args),
        Command::Merge(args) => commands::merge::run(args),
        Command::Trade(args) => commands::trade::run(args),
        Command::Apply(args) => commands::relight::apply(args),
        Command::Direct(args) => commands::relight::direct(args),
        Command::Info { file } => commands::info::run(file),
        Command::Compress(args) => commands::compress::run(args),
        Command::Sweep(args) => commands::relight::sweep(args),
        Command::Sh { command } => commands::sh::run(command),
        Command::View(args) => commands::view::run(args),
        Command::Demo { output } => commands::demo::run(output),
    }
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
