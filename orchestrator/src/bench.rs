//! `react bench`: measurements that go into the README.

use std::process::ExitCode;

#[derive(clap::Subcommand, Debug)]
pub enum BenchCommand {}

pub fn run(what: BenchCommand) -> Result<ExitCode, String> {
    match what {}
}
