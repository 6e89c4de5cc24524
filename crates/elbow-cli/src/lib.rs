//! `elbow`: the command-line face of the `elbow` library.
//!
//! Parse, run, report: every error becomes a one-line message on stderr and an exit status
//! in [`main`], and nowhere else. The binary is `src/main.rs`, one call into this library.
//! The file formats, the run report and the output writer are the shared crate's
//! (`elbow_scenario`), which the other front ends (Python, the lab) use directly.

// Every `println!`/`print!` of the crate goes through `out`, which never panics on a closed
// or full standard output (the std macros do).
macro_rules! println {
    () => { $crate::out::write(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::out::write(format_args!("{}\n", format_args!($($arg)*))) };
}
macro_rules! print {
    ($($arg:tt)*) => { $crate::out::write(format_args!($($arg)*)) };
}

mod commands;
mod context;
pub mod error;
mod export;
pub mod files;
pub mod out;
mod signals;

use clap::{CommandFactory, Parser, Subcommand};
use context::Context;
use std::io::{self, Write as _};
use std::process::ExitCode;

/// One line on standard error; a closed standard error is not worth a panic.
fn say(line: &str) {
    let mut e = io::stderr().lock();
    let _ = writeln!(e, "{}", line.trim_end());
}

#[derive(Parser)]
#[command(
    name = "elbow",
    version,
    about = "Model, analyse and simulate a planar two-link (2R elbow) arm",
    long_about = "Model, analyse and simulate a planar two-link (2R elbow) arm.\n\n\
        Units: SI; angles in radians unless --deg. q2 is relative to link 1 unless --absolute."
)]
struct Cli {
    #[command(flatten)]
    ctx: context::GlobalArgs,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Forward kinematics: elbow and tip positions.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow fk 0.3 0.5\n  elbow fk 30 45 --deg --json\n  elbow fk 0.3 1.2 --absolute --arm spong"
    )]
    Fk(commands::fk::Args),
    /// Tip Jacobian, its determinant and the manipulability.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow jacobian 0.3 0.5\n  elbow jacobian 0.3 0 --json        # a singular pose\n  elbow jacobian 30 60 --deg --absolute"
    )]
    Jacobian(commands::jacobian::Args),
    /// Closed-form inverse kinematics for a tip target.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow ik 1.2 0.5\n  elbow ik 1.2 0.5 --branch down --json\n  elbow ik 0.8 0.3 --near 0.5 -1.0"
    )]
    Ik(commands::ik::Args),
    /// Joint torques for a tip force: J^T F, the gravity load g(q) and their sum.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow statics 0.3 0.5 --force 20 0\n  elbow statics 0.3 0.5 --force 20 0 --with-gravity --json\n  elbow statics 30 60 --deg --force 0 -10"
    )]
    Statics(commands::statics::Args),
    /// Mass matrix, Coriolis and gravity torques, accelerations and energy at a state.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow dynamics 0.3 0.5 0 0\n  elbow dynamics 0.3 0.5 1 -2 --tau 5 1 --json\n  elbow dynamics 0.3 0.8 1 -1 --absolute"
    )]
    Dynamics(commands::dynamics::Args),
    /// Write the arm as a URDF or MuJoCo MJCF model.
    #[command(
        after_help = "Examples:\n  elbow export urdf --out arm.urdf\n  elbow export mjcf --arm spong --json\n  elbow export urdf > arm.urdf"
    )]
    Export(commands::export::Args),
    /// Draw a figure: free-body diagrams, a pose, the workspace, IK branches, a run's strobe.
    #[command(subcommand)]
    Draw(commands::draw::What),
    /// Arm parameters, reach, workspace and Denavit-Hartenberg table.
    #[command(
        after_help = "Examples:\n  elbow info\n  elbow info --arm spong --json\n  elbow info --deg"
    )]
    Info,
    /// Linear-quadratic regulator (gain K, cost-to-go S) about an equilibrium.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow lqr --arm spong --json\n  elbow lqr --arm spong --q 10 10 1 1 --r 1 --dt 0.01\n  elbow lqr --at 1.2,0.3 --json"
    )]
    Lqr(commands::lqr::Args),
    /// Optimise a trajectory (iLQR / box-DDP) for a problem file; writes trajectory.csv and plan.json.
    Plan(commands::plan::Args),
    /// The RealAIGym leaderboard score of a run (sim_swingup.csv, gzipped or not).
    Score(commands::score::Args),
    /// Time the hot operations on this machine (ns per call).
    #[command(after_help = "Examples:\n  elbow bench\n  elbow bench --json --rounds 5")]
    Bench(commands::bench::Args),
    /// Run many variations of a scenario in parallel (or merge shard outputs).
    #[command(
        after_help = "Examples:\n  elbow sweep scenarios/sweeps/spring-gains.toml --out gains.csv\n  elbow sweep study.toml --shard 2/8 --out part-2.csv --resume\n  elbow sweep merge part-*.csv --out study.csv"
    )]
    Sweep(commands::sweep::Args),
    /// Run a scenario (default: the built-in wall push) and write its time series and summary.
    #[command(
        after_help = "Examples:\n  elbow simulate\n  elbow simulate scenarios/spring-damped.toml --out spring --no-plots\n  elbow simulate scenarios/passive-swing.toml --json --deg"
    )]
    Simulate(commands::simulate::Args),
    /// Serve the interactive teaching lab in the browser (until Ctrl-C).
    #[cfg(feature = "lab")]
    #[command(
        after_help = "Examples:\n  elbow lab\n  elbow lab --port 0 --no-open --arm spong\n  elbow lab scenarios/spring-undamped.toml"
    )]
    Lab(commands::lab::Args),
    /// Fit the arm's parameters to measured runs, or design an excitation trajectory.
    Sysid(commands::sysid::Args),
}

/// The whole command line: parse the arguments, run the command, report.
pub fn main() -> ExitCode {
    // No output of a command may replace one of its inputs (`sweep s.toml --out s.toml`).
    elbow_scenario::output::guard_inputs();
    match Cli::try_parse() {
        Ok(cli) => report(run(cli)),
        Err(e) => parse_failure(&e),
    }
}

/// What `run` returned, as an exit status: a closed pipe ends quietly; a full or broken
/// standard output is an I/O error; an error is one line on standard error.
fn report(result: error::CliResult<()>) -> ExitCode {
    if let Some((closed_pipe, kind)) = out::failure() {
        if closed_pipe {
            return ExitCode::from(result.err().map_or(0, |e| error::exit_code(e.kind)));
        }
        return stdout_failed(kind);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if !e.message.is_empty() {
                say(&format!("elbow: {e}"));
            }
            ExitCode::from(error::exit_code(e.kind))
        }
    }
}

/// Standard output failed with `kind` (not a closed pipe): say so, exit 1.
fn stdout_failed(kind: io::ErrorKind) -> ExitCode {
    let e = io::Error::from(kind);
    say(&format!("elbow: cannot write to standard output: {e}"));
    ExitCode::from(error::EXIT_IO)
}

/// clap's verdict on the arguments: help and version are printed (and fail like any output
/// into a full disk); a missing command names the commands; anything else is one line that
/// points to the subcommand's help.
fn parse_failure(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        print!("{e}");
        return match out::failure() {
            None | Some((true, _)) => ExitCode::SUCCESS,
            Some((false, kind)) => stdout_failed(kind),
        };
    }
    if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        // clap prints the whole help here; a failure is one line: name the commands.
        let help = e.render().to_string();
        let names: Vec<&str> = help
            .lines()
            .skip_while(|l| !l.starts_with("Commands:"))
            .skip(1)
            .take_while(|l| !l.trim().is_empty())
            .filter_map(|l| l.split_whitespace().next())
            .filter(|n| *n != "help")
            .collect();
        say(&format!(
            "elbow: give a command: {} (see 'elbow --help')",
            names.join(", ")
        ));
        return ExitCode::from(error::EXIT_INPUT);
    }
    let said = one_line(e);
    // Point to the help of the subcommand the arguments were for.
    let sub = subcommand_path(&Cli::command());
    say(&format!("elbow: {said} (see 'elbow {sub}--help')"));
    ExitCode::from(error::EXIT_INPUT)
}

/// clap explains over several lines; keep what precedes the usage, on one line, and say
/// which values an option of two takes (clap: "2 values required for '--force <FX> <FY>'
/// but 1 was provided").
fn one_line(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let said: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    let said = said.join(" ");
    let said = said.strip_prefix("error: ").unwrap_or(&said);
    match (e.kind(), said.split_once("values required for '")) {
        (clap::error::ErrorKind::WrongNumberOfValues, Some((_, rest))) => {
            match rest.split_once('\'') {
                Some((arg, _)) => {
                    let mut words = arg.split_whitespace();
                    let flag = words.next().unwrap_or(arg);
                    let names: Vec<String> = words
                        .map(|w| w.trim_matches(['<', '>']).to_string())
                        .collect();
                    format!("{flag} takes {}", names.join(" "))
                }
                None => said.to_string(),
            }
        }
        _ => said.to_string(),
    }
}

/// The subcommands named on the command line (`"draw fbd "`), for pointing at their help.
fn subcommand_path(cmd: &clap::Command) -> String {
    let mut path = String::new();
    let mut cmd = cmd;
    for arg in std::env::args().skip(1) {
        match cmd.find_subcommand(&arg) {
            Some(sub) => {
                path.push_str(sub.get_name());
                path.push(' ');
                cmd = sub;
            }
            None if arg.starts_with('-') => continue,
            None => break,
        }
    }
    path
}

/// A global flag given to a command where it means nothing is an error, not ignored.
fn check_flags(cli: &Cli) -> error::CliResult<()> {
    let g = &cli.ctx;
    let (name, deg, absolute, json, arm) = match &cli.command {
        // (command, --deg means something, --absolute, --json, --arm)
        Command::Export(_) => ("export", false, false, true, true),
        Command::Bench(_) => ("bench", false, false, true, true),
        Command::Score(_) => ("score", false, false, true, false),
        Command::Plan(_) => ("plan", false, false, true, true),
        Command::Sweep(a) if a.spec.as_os_str() == "merge" => {
            ("sweep merge", false, false, true, false)
        }
        Command::Sweep(_) => ("sweep", false, false, true, true),
        Command::Info => ("info", true, false, true, true),
        Command::Lqr(_) => ("lqr", true, true, true, true),
        #[cfg(feature = "lab")]
        Command::Lab(_) => ("lab", false, false, false, true),
        Command::Draw(commands::draw::What::Strobe { .. }) => {
            ("draw strobe", false, false, true, true)
        }
        _ => return Ok(()),
    };
    for (flag, given, means) in [
        ("--deg", g.deg, deg),
        ("--absolute", g.absolute, absolute),
        ("--json", g.json, json),
        ("--arm", g.arm.is_some(), arm),
    ] {
        if given && !means {
            return Err(error::CliError::input(format!(
                "{flag} has no meaning for 'elbow {name}'; leave it out (see 'elbow {name} --help')"
            )));
        }
    }
    Ok(())
}

fn run(cli: Cli) -> error::CliResult<()> {
    check_flags(&cli)?;
    let ctx = Context::new(&cli.ctx)?;
    match cli.command {
        Command::Fk(a) => commands::fk::run(&ctx, &a),
        Command::Jacobian(a) => commands::jacobian::run(&ctx, &a),
        Command::Ik(a) => commands::ik::run(&ctx, &a),
        Command::Statics(a) => commands::statics::run(&ctx, &a),
        Command::Dynamics(a) => commands::dynamics::run(&ctx, &a),
        Command::Export(a) => commands::export::run(&ctx, &a),
        Command::Draw(w) => commands::draw::run(&ctx, &w),
        Command::Info => commands::info::run(&ctx),
        Command::Lqr(a) => commands::lqr::run(&ctx, &a),
        Command::Bench(a) => commands::bench::run(&ctx, &a),
        Command::Score(a) => commands::score::run(&ctx, &a),
        Command::Plan(a) => commands::plan::run(&ctx, &a),
        Command::Sweep(a) => commands::sweep::run(&ctx, &a),
        Command::Simulate(a) => commands::simulate::run(&ctx, &a),
        #[cfg(feature = "lab")]
        Command::Lab(a) => commands::lab::run(&ctx, &a),
        Command::Sysid(a) => commands::sysid::run(&ctx, &a),
    }
}
