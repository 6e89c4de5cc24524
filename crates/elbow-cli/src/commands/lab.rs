//! `elbow lab [--port N] [--host ADDR] [--no-open] [--arm FILE|PRESET] [SCENARIO]`: the
//! interactive teaching page, served until Ctrl-C or SIGTERM.
//!
//! The first line on stdout is exactly `elbow lab: http://HOST:PORT/`. The page reads arm
//! and scenario TOML through the shared crate's readers (`elbow_scenario`), as `elbow
//! simulate` does (`elbow_lab::inputs`).

use crate::context::Context;
use crate::error::{CliError, CliResult};
use elbow_lab::LabOptions;
use elbow_scenario::scenario::{self, Inputs};
use elbow_scenario::source::read_text;
use std::io::Write;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

#[derive(clap::Args)]
pub struct Args {
    /// Port to listen on; 0 picks a free one.
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// Address to listen on. Anything but loopback makes the lab reachable from other machines.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    pub host: IpAddr,
    /// Do not open a browser.
    #[arg(long)]
    pub no_open: bool,
    /// A scenario file to load into the page.
    pub scenario: Option<PathBuf>,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let scenario_text = match &a.scenario {
        None => None,
        Some(p) => {
            let text = read_text(p)?;
            // Invalid input fails here, before anything listens.
            let base = p.parent().map(Path::to_path_buf).unwrap_or_default();
            scenario::parse(&p.display().to_string(), &text, &Inputs::files(&base))?;
            Some(text)
        }
    };
    if !a.host.is_loopback() {
        eprintln!(
            "elbow lab: warning: listening on {}, reachable from other machines; the lab has no authentication",
            a.host
        );
    }
    let listener = std::net::TcpListener::bind(SocketAddr::new(a.host, a.port))
        .and_then(|l| l.set_nonblocking(true).map(|()| l))
        .map_err(|e| CliError::io(format!("cannot listen on {}:{}: {e}", a.host, a.port)))?;
    let addr = listener
        .local_addr()
        .map_err(|e| CliError::io(format!("cannot read the bound address: {e}")))?;
    let url = format!("http://{addr}/");
    println!("elbow lab: {url}");
    let _ = std::io::stdout().flush();
    if !a.no_open && has_display() {
        open_browser(&url);
    }
    let options = LabOptions {
        arm: ctx.arm.clone(),
        scenario: scenario_text,
    };
    elbow_lab::run(listener, options).map_err(|e| CliError::io(format!("server failed: {e}")))?;
    eprintln!("elbow lab: stopped");
    Ok(())
}

fn has_display() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()))
}

/// Ask the desktop to open `url`; a failure is a note, not an error (the URL is printed).
fn open_browser(url: &str) {
    match Command::new("xdg-open")
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
    {
        Ok(mut child) => {
            std::thread::spawn(move || child.wait());
        }
        Err(e) => eprintln!("elbow lab: could not open a browser ({e}); open {url} yourself"),
    }
}
