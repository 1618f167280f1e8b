//! The `meshfix` binary: flags in, [`meshfix::pipeline::run_batch`], exit code out.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    if let Some(missing) = missing_cpu_features() {
        eprintln!(
            "meshfix: this build is compiled for x86-64-v3 and this CPU lacks {missing}; \
             rebuild it with RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"
        );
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
