//! `elbow export urdf|mjcf [--out FILE]`: the arm as a URDF or a MuJoCo MJCF model.

use crate::context::Context;
use crate::error::CliResult;
use crate::export::{mjcf::Mjcf, urdf::Urdf, Exporter};
use std::path::PathBuf;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    Urdf,
    Mjcf,
}

#[derive(clap::Args)]
pub struct Args {
    /// The model format.
    #[arg(value_enum)]
    pub format: Format,
    /// Write here instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let exporter: &dyn Exporter = match a.format {
        Format::Urdf => &Urdf,
        Format::Mjcf => &Mjcf,
    };
    let text = exporter.export(&ctx.arm);
    let format = match a.format {
        Format::Urdf => "urdf",
        Format::Mjcf => "mjcf",
    };
    match &a.out {
        None if ctx.json => ctx.print_json(&serde_json::json!({
            "format": format, "path": null, "bytes": text.len(), "model": text,
        })),
        None => print!("{text}"),
        Some(p) => {
            let _lock = elbow_scenario::output::Lock::for_file(p)?;
            elbow_scenario::output::write_file(p, text.as_bytes())?;
            if ctx.json {
                ctx.print_json(&serde_json::json!({
                    "format": format, "path": p.display().to_string(), "bytes": text.len(),
                }));
            } else {
                println!("wrote {} ({} bytes, {format})", p.display(), text.len());
            }
        }
    }
    Ok(())
}
