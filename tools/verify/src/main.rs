//! akro-verify MISSION [options]: a verification campaign of a mission (QGC WPL, QGC .plan or a
//! built-in show) over a declared distribution; see docs/verify.md.

use akro_verify::campaign::{worst, write_track_csv};
use akro_verify::{fly, run_campaign, stats, thinned_track, Distribution, Mission, RunRecord, Span};
use clap::Parser;
use std::collections::BTreeSet;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(name = "akro-verify", about = "Verification campaign: N lockstep runs of a mission over a declared distribution, each run a seed")]
struct Cli {
    /// QGC WPL file, QGC .plan, or a built-in: @demo-show, @demo-show-roll29, @lockstep-show.
    mission: String,
    /// Number of runs (seeds seed0 .. seed0 + runs − 1).
    #[arg(long, default_value_t = 100)]
    runs: u64,
    #[arg(long, default_value_t = 0)]
    seed0: u64,
    /// The seeds A..B (A included, B not), instead of --runs/--seed0 (ray_verify.py's batches).
    #[arg(long)]
    seeds: Option<Span>,
    /// Fly this one seed and print its record (the replay of a failing run).
    #[arg(long)]
    replay: Option<u64>,
    /// Threads (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Stream every run's record to this file as a JSON line as it finishes ("-": stdout).
    #[arg(long)]
    out: Option<String>,
    /// Skip the seeds already in --out (a stopped campaign goes on).
    #[arg(long)]
    resume: bool,
    /// Write the HTML report into this directory (tracks, the worst run, plots; runs.jsonl there
    /// if --out is not given).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Write every run's track thinned to 1 Hz here as JSON lines (default with --report:
    /// DIR/tracks.jsonl; ray_verify.py collects them from its tasks).
    #[arg(long)]
    tracks: Option<PathBuf>,
    #[command(flatten)]
    dist: Distribution,
}

fn quote(s: &str) -> String {
    if s.chars().all(|c| c.is_ascii_alphanumeric() || "@/._-+:=,".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The command that flies `seed` alone, bit for bit.
fn replay_command(mission: &str, d: &Distribution, seed: u64) -> String {
    let mut v = vec!["akro-verify".to_string(), quote(mission), "--replay".into(), seed.to_string()];
    v.extend(d.to_args().iter().map(|a| quote(a)));
    v.join(" ")
}

/// The records already in `path` (for --resume). A last line without its newline — a campaign
/// killed mid-write — is cut off the file, so its seed is flown again and the appended lines
/// start on a line of their own.
fn recorded(path: &str) -> Result<Vec<RunRecord>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{path}: {e}")),
    };
    let complete = text.rfind('\n').map_or(0, |i| i + 1);
    if complete < text.len() {
        let f = std::fs::OpenOptions::new().write(true).open(path).map_err(|e| format!("{path}: {e}"))?;
        f.set_len(complete as u64).map_err(|e| format!("{path}: {e}"))?;
    }
    Ok(text[..complete].lines().filter_map(|l| serde_json::from_str(l).ok()).collect())
}

fn python() -> String {
    if let Ok(p) = std::env::var("AKRO_PYTHON") {
        return p;
    }
    let venv = concat!(env!("CARGO_MANIFEST_DIR"), "/../../.venv/bin/python");
    if std::path::Path::new(venv).exists() {
        venv.to_string()
    } else {
        "python3".to_string()
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Err(e) = cli.dist.validate() {
        eprintln!("akro-verify: {e}");
        return ExitCode::from(2);
    }
    let mission = match Mission::load(&cli.mission) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("akro-verify: {e}");
            return ExitCode::from(2);
        }
    };
    let d = &cli.dist;
    if let Some(seed) = cli.replay {
        let f = fly(&mission, d, seed);
        println!("{}", serde_json::to_string(&f.record).expect("records serialise"));
        let r = &f.record;
        eprintln!(
            "seed {seed}: {}; lowest {} m above ground, path RMS {} m, duration {} s",
            r.reason.as_deref().unwrap_or("ok"),
            r.min_agl_m.map_or("-".into(), |v| format!("{v:.2}")),
            r.path_rms_m.map_or("-".into(), |v| format!("{v:.3}")),
            r.duration_s.map_or("-".into(), |v| format!("{v:.1}"))
        );
        return if r.ok { ExitCode::SUCCESS } else { ExitCode::FAILURE };
    }
    let all: Vec<u64> = match cli.seeds {
        Some(s) if s.lo >= 0.0 && s.lo.fract() == 0.0 && s.hi.fract() == 0.0 => (s.lo as u64..s.hi as u64).collect(),
        Some(s) => {
            eprintln!("akro-verify: --seeds {s}: want whole numbers A..B");
            return ExitCode::from(2);
        }
        None => (cli.seed0..cli.seed0.saturating_add(cli.runs)).collect(),
    };
    let out = cli.out.clone().or_else(|| cli.report.as_ref().map(|d| d.join("runs.jsonl").to_string_lossy().into_owned()));
    let to_stdout = out.as_deref() == Some("-");
    if let Some(dir) = &cli.report {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("akro-verify: {}: {e}", dir.display());
            return ExitCode::FAILURE;
        }
    }
    // Human-readable lines go where the records do not.
    let say = |s: &str| {
        if to_stdout {
            eprintln!("{s}");
        } else {
            println!("{s}");
        }
    };
    let mut records: Vec<RunRecord> = Vec::new();
    if cli.resume {
        match out.as_deref() {
            Some(p) if p != "-" => match recorded(p) {
                Ok(r) => records = r,
                Err(e) => {
                    eprintln!("akro-verify: {e}");
                    return ExitCode::FAILURE;
                }
            },
            _ => {
                eprintln!("akro-verify: --resume needs --out FILE (or --report DIR)");
                return ExitCode::from(2);
            }
        }
    }
    let done: BTreeSet<u64> = records.iter().map(|r| r.seed).collect();
    records.retain(|r| all.binary_search(&r.seed).is_ok());
    let todo: Vec<u64> = all.iter().copied().filter(|s| !done.contains(s)).collect();
    let open = |p: &std::path::Path, append: bool| std::fs::OpenOptions::new().create(true).append(append).write(true).truncate(!append).open(p);
    let mut sink: Box<dyn Write> = match out.as_deref() {
        Some("-") => Box::new(std::io::stdout()),
        Some(p) => match open(p.as_ref(), cli.resume) {
            Ok(f) => Box::new(f),
            Err(e) => {
                eprintln!("akro-verify: {p}: {e}");
                return ExitCode::FAILURE;
            }
        },
        None => Box::new(std::io::sink()),
    };
    let mut tracks: Option<std::fs::File> = None;
    if let Some(path) = cli.tracks.clone().or_else(|| cli.report.as_ref().map(|d| d.join("tracks.jsonl"))) {
        match open(&path, cli.resume) {
            Ok(f) => tracks = Some(f),
            Err(e) => {
                eprintln!("akro-verify: {}: {e}", path.display());
                return ExitCode::FAILURE;
            }
        }
    }
    let jobs = cli.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if !done.is_empty() {
        say(&format!("resuming: {} of {} seeds already in {}", all.len() - todo.len(), all.len(), out.as_deref().unwrap_or("")));
    }
    let bar = if std::io::stderr().is_terminal() && !to_stdout {
        let b = indicatif::ProgressBar::new(todo.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, {per_sec}, ETA {eta} {msg}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut failed = records.iter().filter(|r| !r.ok).count();
    let mut write_error = None;
    let wall = run_campaign(&mission, d, &todo, jobs, |f| {
        let line = serde_json::to_string(&f.record).expect("records serialise");
        if let Err(e) = writeln!(sink, "{line}").and_then(|_| sink.flush()) {
            write_error.get_or_insert(e.to_string());
        }
        if let Some(t) = tracks.as_mut() {
            let tl = serde_json::to_string(&thinned_track(&f)).expect("tracks serialise");
            if let Err(e) = writeln!(t, "{tl}") {
                write_error.get_or_insert(e.to_string());
            }
        }
        if !f.record.ok {
            failed += 1;
            let msg = format!(
                "FAIL seed {}: {}; replay: {}",
                f.record.seed,
                f.record.reason.as_deref().unwrap_or(""),
                replay_command(&mission.spec, d, f.record.seed)
            );
            bar.suspend(|| say(&msg));
            bar.set_message(format!("{failed} failed"));
        }
        bar.inc(1);
        records.push(f.record);
    });
    bar.finish_and_clear();
    let wall = match wall {
        Ok(w) => w,
        Err(e) => {
            eprintln!("akro-verify: thread pool: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Some(e) = write_error {
        eprintln!("akro-verify: writing the results: {e}");
        return ExitCode::FAILURE;
    }
    records.sort_by_key(|r| r.seed);
    say(&format!(
        "{} runs of {} ({} flown now on {jobs} threads in {wall:.1} s, {:.2} runs/s)",
        records.len(),
        mission.spec,
        todo.len(),
        todo.len() as f64 / wall.max(1e-9)
    ));
    say(stats::summary(&records, d.floor_m).trim_end());
    if let Some(w) = worst(&records) {
        let lowest = format!("lowest {} m above ground", w.min_agl_m.map_or("-".into(), |v| format!("{v:.1}")));
        // (A floor breach names its lowest point already.)
        let what = match w.reason.as_deref() {
            Some(r) if r.contains("lowest") => r.to_string(),
            Some(r) => format!("{r}; {lowest}"),
            None => format!("good; {lowest}"),
        };
        say(&format!("worst run: seed {} ({what}): {}", w.seed, replay_command(&mission.spec, d, w.seed)));
    }
    if let (Some(dir), Some(w)) = (&cli.report, worst(&records)) {
        // The worst run flown again (the same bits) for its full track.
        let f = fly(&mission, d, w.seed);
        let csv = dir.join("worst.csv");
        if let Err(e) = write_track_csv(&f.samples, &csv) {
            eprintln!("akro-verify: {}: {e}", csv.display());
            return ExitCode::FAILURE;
        }
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/report.py");
        let runs = out.clone().unwrap_or_default();
        let title = format!("{} — {}", mission.spec, d.to_args().join(" "));
        let st = std::process::Command::new(python())
            .args([script, "--runs", &runs, "--dir"])
            .arg(dir)
            .args(["--worst-seed", &w.seed.to_string(), "--floor-m", &d.floor_m.to_string(), "--title", &title])
            .status();
        match st {
            Ok(s) if s.success() => say(&format!("report: {}", dir.join("index.html").display())),
            other => {
                eprintln!("akro-verify: report.py failed ({other:?}); run it by hand: {} {script} --runs {runs} --dir {}", python(), dir.display());
                return ExitCode::FAILURE;
            }
        }
    }
    if records.iter().all(|r| r.ok) {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
