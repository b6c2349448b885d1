//! `vkgate`: thin entry point; see the library for the work.

use clap::Parser;

fn main() {
    let cli = vkgate::cli::Cli::parse();
    std::process::exit(vkgate::cli::main_with(cli));
}
