//! The `souschef` binary: parses the command line and hands over to a driver.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}
