//! `waverider`: the command-line front end of the workbench. Parsing, calling the library
//! and printing only; every number is computed in `waverider-model` / `waverider-analysis`.
//!
//! Exit codes: 0 success, 2 bad input (unparseable, out of range, unknown key, missing
//! file), 1 a computation that failed (no trim, no convergence), 130 interrupted (SIGINT,
//! SIGTERM).

mod cli;

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    // The first SIGINT or SIGTERM asks the computation to stop: it returns at the next
    // control instant (or box generation), the files written so far are whole, nothing
    // half-written is left (exit code 130). A second one ends the process at once.
    let _ = ctrlc::set_handler(|| {
        static ASKED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
        if ASKED.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(130);
        }
        waverider_analysis::interrupt::request();
    });
    let args = cli::Cli::parse();
    match cli::run(&args) {
        Ok(text) => {
            let mut out = std::io::stdout().lock();
            match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
                Ok(()) => ExitCode::SUCCESS,
                // A closed pipe (`waverider ... | head`) is not an error of ours.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: cannot write to stdout: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Err(e) => {
            if let Some(run) = e.downcast_ref::<cli::error::FailedRun>() {
                print!("{}", run.output);
            }
            eprintln!("error: {}", cli::error::one_line(&e));
            ExitCode::from(cli::error::exit_code(&e))
        }
    }
}
