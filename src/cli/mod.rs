//! The `luz` command line, on ripgrep's low/high arguments model: [`args`] holds the clap
//! structs as parsed; [`hiargs`] resolves a render's once into the library's `LoadOptions`,
//! `RenderSettings` and an output plan; [`render`] and [`tools`] are the handlers; [`outputs`]
//! is the one image writer. Imports run one way: args ← hiargs ← {render, tools} ← this;
//! outputs ← {render, tools}.

pub mod args;
pub mod hiargs;
pub mod outputs;
pub mod render;
pub mod tools;

use anyhow::Result;
use clap::Parser;

use args::{Cli, Command};
use hiargs::HiArgs;

/// Parses the command line and runs it; returns the exit code of a run without error.
pub fn run() -> Result<i32> {
    let cli = Cli::parse();
    if let Some(m) = cli.max_memory {
        luz::limits::set_max_memory(m);
    }
    Ok(match cli.command {
        Command::Render(args) => render::render_cmd(HiArgs::from_low_args(*args, false)?)?,
        Command::Reference(args) => render::render_cmd(HiArgs::from_low_args(*args, true)?)?,
        other => {
            tools::run_tool(other)?;
            0
        }
    })
}
