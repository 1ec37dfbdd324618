//! akrod: the akro autopilot daemon (tokio shell around the flight core).
use akrod::cli::{check, Cli};
use clap::Parser;

use std::io::IsTerminal;

fn main() {
    // Colour codes only on a terminal: a captured stderr (a log file, a test) stays plain text.
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")))
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .init();
    let cli = Cli::parse();
    if cli.params_md {
        print!("{}", akrod::services::param_table::markdown());
        return;
    }
    let opts = match check(cli) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("akrod: {e}");
            std::process::exit(2);
        }
    };
    // Each instance (--instances; one by default) prepared: any refusal refuses the start.
    let mut list = Vec::new();
    for i in 0..opts.cli.instances {
        let o = akrod::instances::instance(&opts, i).and_then(|o| akrod::run::prepare(&o).map(|p| (o, p)));
        match o {
            Ok(x) => list.push(x),
            Err(e) => {
                let which = if opts.cli.instances > 1 { format!("instance {i}: ") } else { String::new() };
                eprintln!("akrod: {which}{e}");
                std::process::exit(2);
            }
        }
    }
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().expect("tokio runtime");
    match rt.block_on(akrod::run::run_instances(list)) {
        Ok(()) => {}
        Err(e @ akrod::run::RunError::Refused(_)) => {
            eprintln!("akrod: {e}");
            std::process::exit(2);
        }
        Err(e) => {
            eprintln!("akrod: {e}");
            std::process::exit(1);
        }
    }
}
