//! The `meshfix` binary: flags in, [`meshfix::pipeline::run_batch`], exit code out.

mod cli;

use std::process::ExitCode;
use std::sync::Arc;

use clap::Parser;

fn main() -> ExitCode {
    if let Some(missing) = missing_cpu_features() {
        cli::say(&format!(
            "meshfix: this build is compiled for x86-64-v3 and this CPU lacks {missing}; \
             rebuild it with RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"
        ));
        return ExitCode::from(2);
    }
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
            cli::say(&format!("meshfix: {err:#}"));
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
        cli::StderrProgress::new(quiet, false).summary(&report);
        return Ok(code);
    }
    let (config, quiet) = command.into_config()?;
    // The human lines on standard output name failed files; JSON does not.
    let human_lines = config.message_format == meshfix::config::MessageFormat::Human
        && config.report == meshfix::pipeline::ReportTarget::Stdout
        && !config.jsonl;
    let progress = Arc::new(cli::StderrProgress::new(quiet, human_lines));
    handle_signals(progress.clone());
    let outcome = match meshfix::pipeline::run_batch(&config, &*progress) {
        Ok(outcome) => outcome,
        // A signal ended the batch: its thread wrote the outputs and ends the process
        // with the signal's exit code; this thread must not exit first.
        Err(meshfix::error::Error::Interrupted) => loop {
            std::thread::park();
        },
        Err(e) => return Err(e.into()),
    };
    progress.summary(&outcome.report);
    Ok(outcome.exit_code)
}

/// On SIGINT (Ctrl-C), SIGTERM or SIGHUP: the running batch's outputs are written from
/// what is known ([`meshfix::pipeline::interrupt`]: `"complete": false`, every
/// finished file, the files in flight as `interrupted`), the bars cleared, a line
/// says so, and the process exits with 128 + the signal's number. A second signal
/// exits at once. Signals that cannot be hooked leave the default behaviour.
fn handle_signals(progress: Arc<cli::StderrProgress>) {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
    else {
        return;
    };
    std::thread::spawn(move || {
        let mut first = true;
        for signal in signals.forever() {
            let code = 128 + signal;
            if !first {
                std::process::exit(code);
            }
            first = false;
            let name = match signal {
                SIGINT => "SIGINT",
                SIGTERM => "SIGTERM",
                _ => "SIGHUP",
            };
            let progress = progress.clone();
            // Written on a thread of its own, so that this loop sees a second signal.
            std::thread::spawn(move || {
                let written = meshfix::pipeline::interrupt(name);
                progress.clear();
                match written {
                    Some((cut, result)) => {
                        let done = cut.report.files.iter().filter(|f| {
                            f.error.as_ref().is_none_or(|e| {
                                e.kind != meshfix::error::ErrorKind::Interrupted
                            })
                        });
                        cli::say(&format!(
                            "meshfix: interrupted by {name}: {} of {} finished; the \
                             report says \"complete\": false",
                            done.count(),
                            cli::count(cut.files, "file", "files"),
                        ));
                        if let Err(e) = result {
                            cli::say(&format!("meshfix: {}", e.message()));
                        }
                    }
                    None => cli::say(&format!("meshfix: interrupted by {name}")),
                }
                std::process::exit(code);
            });
        }
    });
}

/// The instruction-set extensions this build was compiled to use (`.cargo/config.toml`
/// builds for x86-64-v3) that the CPU does not have, checked before any work: without
/// it the first AVX2 instruction would end the process with SIGILL and no word.
fn missing_cpu_features() -> Option<String> {
    #[cfg(target_arch = "x86_64")]
    {
        let mut missing = Vec::new();
        macro_rules! need {
            ($($f:tt),*) => {$(
                if cfg!(target_feature = $f) && !std::is_x86_feature_detected!($f) {
                    missing.push($f);
                }
            )*};
        }
        need!("avx", "avx2", "fma", "bmi1", "bmi2", "lzcnt", "movbe", "f16c");
        if !missing.is_empty() {
            return Some(missing.join(", "));
        }
    }
    None
}
