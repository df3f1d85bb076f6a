//! The `enap` command line. All logic lives in the library; this file only dispatches.

use std::process::ExitCode;

use clap::Parser;

/// mimalloc keeps freed memory for reuse where glibc's allocator returns it to the system and
/// faults it in again: training allocates and frees tensors of hundreds of kilobytes per batch.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    enap::robot::nn::prefer_inline_elementwise();
    let cli = enap::cli::Cli::parse();
    match enap::cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
