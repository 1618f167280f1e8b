//! The `meshfix` binary: flags in, [`meshfix::pipeline::run_batch`], exit code out.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    match run() {
        Ok(code) => ExitCode::from(code),
        Err(err) => {
            // A closed pipe (`meshfix check . | head`) is not an error (ripgrep): the
            // batch has stopped starting files, and we leave quietly.
            if err.chain().any(|e| {
                e.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) {
                return ExitCode::SUCCESS;
            }
            eprintln!("meshfix: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn run() -> anyhow::Result<u8> {
    let command = cli::Args::parse().command;
    if let cli::Command::Codes(c) = &command {
        use std::io::Write;
        std::io::stdout().write_all(c.render().as_bytes())?;
        return Ok(0);
    }
    if let cli::Command::Render(r) = command {
        let quiet = r.quiet;
        let (report, code) = r.run()?;
        cli::StderrProgress::new(quiet).summary(&report);
        return Ok(code);
    }
    let (config, quiet) = command.into_config()?;
    let progress = cli::StderrProgress::new(quiet);
    let outcome = meshfix::pipeline::run_batch(&config, &progress)?;
    progress.summary(&outcome.report);
    Ok(outcome.exit_code)
}
