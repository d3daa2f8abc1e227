//! The `luz` command line: parse → load the scene → render → write (see [`cli`]).
#![deny(unsafe_code)]

mod cli;
#[allow(unsafe_code)] // signal handlers through libc
mod signals;

fn main() {
    match cli::run() {
        Ok(0) => {}
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("luz: error: {e:#}");
            std::process::exit(2);
        }
    }
}
