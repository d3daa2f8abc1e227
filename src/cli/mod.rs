//! The `luz` command line, on ripgrep's low/high arguments model: [`args`] holds the clap
//! structs as parsed; [`hiargs`] resolves a render's once into the library's `LoadOptions`,
//! `RenderSettings` and an output plan; [`render`] and [`tools`] are the handlers; [`outputs`]
//! is the one image writer. Imports run one way: args ← hiargs ← {render, tools} ← this.

pub mod args;
pub mod hiargs;
pub mod outputs;
pub mod render;
pub mod tools;

use anyhow::Result;
use clap::Parser;

use crate::signals;
use args::{Cli, Command};
use hiargs::HiArgs;

/// Exit codes (README, "Exit codes"): 0 complete; 2 bad input (also a refusal with a memory
/// estimate); 3 stopped early with the work saved; 130/143 a second SIGINT/SIGTERM. `check`,
/// `bvh-check` and `diff --max-relmse` exit 1 when what they test fails.
pub const EXIT_STOPPED: i32 = 3;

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
