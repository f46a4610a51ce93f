//! The command line (clap): `agrivib serve`, `agrivib worker`, `agrivib run`,
//! `agrivib scenarios`, `agrivib paper`.
//!
//! Exit status: 0 done; 2 a mistake in the command line or in the scenario (the message on
//! stderr names the field and the value); 1 the run failed or the output could not be written.

use crate::cli_batch::{is_batch, render, run_all, Format};
use crate::progress::Progress;
use crate::serve::{serve, ServeOptions};
use crate::worker::{work, WorkerOptions};
use agrivib_scenarios::{
    merge_patch, parse_json, preset_names, request::preset_scenario, run, BatchRequest, FieldError,
    ScenarioRequest, ScenarioResult,
};
use anyhow::Context;
use clap::{CommandFactory, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Ride vibration of a six-wheel electric-drive agricultural vehicle (11-DOF model): a
/// scenario server and its command line.
#[derive(Debug, Parser)]
#[command(name = "agrivib", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the scenario API over HTTP (jobs stored in DIR/agrivib.sqlite3); prints
    /// `listening on http://ADDR` on stdout once it listens
    Serve(ServeOptions),
    /// Run the jobs of a PostgreSQL store shared with `serve --database` (serves only
    /// /healthz, with --addr); prints `listening on http://ADDR` or `working on URL` once it
    /// takes jobs
    Worker(WorkerOptions),
    /// Run one scenario and print its results JSON on stdout
    Run(RunOptions),
    /// List the presets (built into the binary from scenarios/presets/)
    Scenarios,
    /// Print the model's calculated parameters at the default parameters: the undamped
    /// natural frequencies and the static tyre loads F_static_1..6 (what a total tyre load is
    /// measured against: below zero is lift-off)
    Model,
    /// Write the paper report (report.md, its SVG figures, timings.txt) into DIR
    Paper {
        /// The directory to write (its report.md, timings.txt and SVGs are replaced)
        dir: PathBuf,
    },
}

/// The options of `agrivib run`: one scenario, or a batch file (the body of `POST
/// /v1/batches`), whose jobs run one after another.
#[derive(Debug, Clone, clap::Args)]
#[command(group(clap::ArgGroup::new("scenario").required(true).args(["file", "preset"])))]
pub struct RunOptions {
    /// A scenario file, or `{"preset": NAME, "overrides": {...}}`; `-` reads stdin
    pub file: Option<String>,
    /// Run a preset by name instead of a file
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// A JSON merge patch applied to the scenario, e.g. '{"duration_s": 5}'
    #[arg(long, value_name = "JSON")]
    pub overrides: Option<String>,
    /// Write the results JSON to OUT instead of stdout
    #[arg(long, short, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Write DIR/<channel>.svg (time history and PSD) for each output (and a_seat with a
    /// seat); for a batch file,
    /// DIR/summary.svg (a_w of a_cab against the numeric swept field with the most values)
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Print the summary table (per job: swept values, status, RMS, a_w, VDV, A(8), verdict
    /// per channel) instead of the results JSON; a batch file prints it as json by default
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub format: Option<Format>,
    /// No progress bar and no warnings on stderr (errors still); the bar is drawn only when
    /// stderr is a terminal and the run lasts over a second
    #[arg(long, short)]
    pub quiet: bool,
}

/// A failure and its exit status.
struct Failure {
    status: u8,
    error: anyhow::Error,
}

impl From<anyhow::Error> for Failure {
    fn from(error: anyhow::Error) -> Failure {
        Failure { status: 1, error }
    }
}

fn input_error(source: &str, e: FieldError) -> Failure {
    Failure {
        status: 2,
        error: anyhow::anyhow!("{source}: {e}"),
    }
}

/// Parses the command line and runs the command; clap prints usage errors itself (exit 2)
/// and `--help` / `--version` (exit 0).
pub fn main() -> ExitCode {
    let cli = checked(Cli::try_parse()).unwrap_or_else(|e| e.exit());
    let outcome = match cli.command {
        Command::Serve(options) => serve(options).map_err(Failure::from),
        Command::Worker(options) => work(options).map_err(Failure::from),
        Command::Run(options) => {
            keep_freed_memory();
            run_command(&options)
        }
        Command::Scenarios => {
            list_presets();
            Ok(())
        }
        Command::Model => {
            print_model();
            Ok(())
        }
        Command::Paper { dir } => paper(&dir).map_err(Failure::from),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("agrivib: {:#}", f.error);
            ExitCode::from(f.status)
        }
    }
}

/// For `agrivib run`, a process that runs one job and exits: glibc's malloc is told to keep
/// the memory a job frees (up to its 32 MiB mmap limit a block, and no trimming of the heap),
/// so that the next buffer of the job reuses pages already mapped instead of faulting in fresh
/// zeroed ones (the run's transforms and histories free and allocate megabytes in turn: a
/// fresh page costs a fault and its zeroing). The process's peak resident set is its live
/// memory as before plus what fragmentation leaves unused; the server keeps glibc's defaults.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before any thread is started.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}

/// The parsed command line, or the usage error of options that do not go together.
fn checked(parsed: Result<Cli, clap::Error>) -> Result<Cli, clap::Error> {
    let cli = parsed?;
    if let Command::Serve(options) = &cli.command {
        if let Some(conflict) = options.conflict() {
            let mut command = Cli::command();
            let serve = command.find_subcommand_mut("serve").expect("serve");
            return Err(serve.error(clap::error::ErrorKind::ValueValidation, conflict));
        }
    }
    Ok(cli)
}

/// `agrivib model`: the calculated parameters at the defaults, from the model's own matrices
/// (the static loads solve `K Y_s = -g M r`; they sum to g × the total mass).
fn print_model() {
    let p = agrivib_model::Parameters::default();
    let v = agrivib_model::Vehicle::new(&p).expect("the default parameters are valid");
    let frequencies: Vec<String> = agrivib_model::response::natural_frequencies(&v)
        .iter()
        .map(|f| format!("{f:.2}"))
        .collect();
    println!(
        "natural frequencies (undamped), Hz: {}",
        frequencies.join(" ")
    );
    println!(
        "static tyre loads F_static_1..6 (gravity {} m/s², positive in compression), kN:",
        p.gravity
    );
    for (i, load) in v.static_loads.iter().enumerate() {
        println!("  F_static_{} {:8.2}", i + 1, load / 1e3);
    }
    let sum: f64 = v.static_loads.iter().sum();
    println!(
        "  sum        {:8.2} = g × total mass {:.0} kg",
        sum / 1e3,
        v.total_mass()
    );
}

fn list_presets() {
    for name in preset_names() {
        let description = preset_scenario(name)
            .and_then(|s| s.description)
            .unwrap_or_default();
        println!("{name}\n    {description}");
    }
}

/// The scenario document a `run` asks for (not yet validated), and where it came from.
fn requested_document(args: &RunOptions) -> Result<(String, serde_json::Value), Failure> {
    let (source, doc) = match (&args.file, &args.preset) {
        (Some(file), _) => {
            let text = if file == "-" {
                std::io::read_to_string(std::io::stdin())
            } else {
                std::fs::read_to_string(file)
            }
            .map_err(|e| Failure {
                status: 2,
                error: anyhow::anyhow!("{file}: cannot read: {e}"),
            })?;
            let doc = parse_json(&text).map_err(|e| input_error(file, e))?;
            (file.clone(), doc)
        }
        (None, Some(name)) => (
            format!("preset {name}"),
            serde_json::json!({ "preset": name }),
        ),
        (None, None) => unreachable!("clap requires a FILE or --preset"),
    };
    // The full document (a preset's with its own overrides), so that `null` in --overrides
    // removes a member of it.
    let mut doc = ScenarioRequest::scenario_document(&doc).map_err(|e| input_error(&source, e))?;
    if let Some(text) = &args.overrides {
        let patch = parse_json(text).map_err(|e| input_error("--overrides", e))?;
        if !patch.is_object() {
            return Err(input_error(
                "--overrides",
                FieldError::new("overrides", patch, "must be a JSON object"),
            ));
        }
        merge_patch(&mut doc, &patch);
    }
    Ok((source, doc))
}

fn run_command(args: &RunOptions) -> Result<(), Failure> {
    let (source, doc) = requested_document(args)?;
    if is_batch(&doc) {
        return run_batch_command(args, &source, &doc);
    }
    let s = agrivib_scenarios::Scenario::from_value(&doc).map_err(|e| input_error(&source, e))?;
    let mut progress = Progress::new(args.quiet);
    let outcome = run(&s, &mut |f| {
        progress.set(f, "run");
        true
    });
    progress.finish();
    let result = outcome.with_context(|| source.clone())?;
    if !args.quiet {
        for line in warning_lines(&result) {
            eprintln!("{line}");
        }
        if let ScenarioResult::FrequencyResponse(frf) = &result {
            eprint!("{}", crate::cli_frf::frf_table(frf));
        }
    }
    if let Some(dir) = &args.plots {
        // the seat's channel too: it is one more output of the result
        let mut channels = s.outputs.clone();
        if s.seat.is_some() {
            channels.push(agrivib_scenarios::seat::SEAT_CHANNEL.to_string());
        }
        write_plots(&result, &channels, dir)?;
    }
    let text = match args.format {
        Some(format) => {
            let table = agrivib_scenarios::SummaryTable::new(vec![crate::cli_batch::row(
                0,
                &s,
                &Ok(result),
            )]);
            render(&table, format)?
        }
        None => serde_json::to_string(&result).context("serialise the result")? + "\n",
    };
    write_output(args, &text)
}

/// The results (or the table) to `--output`, or stdout.
fn write_output(args: &RunOptions, text: &str) -> Result<(), Failure> {
    match &args.output {
        Some(out) => {
            std::fs::write(out, text).with_context(|| format!("{}: cannot write", out.display()))?
        }
        None => print!("{text}"),
    }
    Ok(())
}

/// `agrivib run BATCH.json`: every job, then the summary table; exit 1 when a job failed (the
/// table is printed all the same, the job `failed` with its reason).
fn run_batch_command(
    args: &RunOptions,
    source: &str,
    doc: &serde_json::Value,
) -> Result<(), Failure> {
    if args.overrides.is_some() {
        return Err(input_error(
            "--overrides",
            FieldError::new(
                "overrides",
                serde_json::Value::Null,
                "applies to one scenario, not a batch file: edit its base or its scenarios",
            ),
        ));
    }
    let scenarios = BatchRequest::scenarios_from(doc).map_err(|e| input_error(source, e))?;
    let mut progress = Progress::new(args.quiet);
    let (table, warnings) = run_all(&scenarios, &mut progress);
    progress.finish();
    if !args.quiet {
        for line in &warnings {
            eprintln!("{line}");
        }
    }
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
        match agrivib_report::plot_batch::batch_svg(&table, &Default::default()) {
            Ok(svg) => {
                let path = dir.join("summary.svg");
                std::fs::write(&path, svg).with_context(|| path.display().to_string())?;
            }
            Err(e) if !args.quiet => eprintln!("warning: no summary plot: {}", e.reason),
            Err(_) => {}
        }
    }
    write_output(args, &render(&table, args.format.unwrap_or(Format::Json))?)?;
    let failed = table.jobs.iter().filter(|r| r.status == "failed").count();
    if failed > 0 {
        return Err(Failure::from(anyhow::anyhow!(
            "{source}: {failed} of {} jobs failed",
            table.jobs.len()
        )));
    }
    Ok(())
}

/// The result's warnings as `agrivib run` prints them on stderr: `warning: <text>`, a
/// compare's with its side (`warning: road_only: <text>`).
pub(crate) fn warning_lines(result: &ScenarioResult) -> Vec<String> {
    result
        .sides()
        .into_iter()
        .flat_map(|(side, run)| {
            run.warnings.iter().map(move |w| {
                if side.is_empty() {
                    format!("warning: {w}")
                } else {
                    format!("warning: {side}: {w}")
                }
            })
        })
        .collect()
}

fn write_plots(result: &ScenarioResult, outputs: &[String], dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    for channel in outputs {
        if let Some(svg) = agrivib_report::plot::channel_svg(result, channel) {
            let path = dir.join(format!("{channel}.svg"));
            std::fs::write(&path, svg).with_context(|| path.display().to_string())?;
        }
    }
    Ok(())
}

fn paper(dir: &Path) -> anyhow::Result<()> {
    let started = Instant::now();
    let report = agrivib_report::paper::generate().context("paper")?;
    report.write(dir).context("paper")?;
    eprintln!(
        "agrivib paper: wrote {} in {:.1} s",
        dir.join("report.md").display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parser_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn serve_options_parse_and_refuse_nonsense() {
        let parse = |s: &str| {
            checked(Cli::try_parse_from(
                format!("agrivib serve {s}").split_whitespace(),
            ))
        };
        let Command::Serve(o) =
            parse("--addr 127.0.0.1:0 --workers=3 --queue-capacity 5 --job-timeout-s 9")
                .unwrap()
                .command
        else {
            panic!("serve")
        };
        assert_eq!(o.addr.port(), 0);
        let q = o.queue();
        assert_eq!((q.workers, q.capacity), (3, 5));
        assert_eq!(q.job_time_limit, std::time::Duration::from_secs(9));
        for bad in [
            "--workers 0",
            "--addr nowhere",
            "--bogus 1",
            "--token",
            "--retention-h -1",
        ] {
            let e = parse(bad).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad}");
        }
        let Command::Serve(o) = parse("--workers 0 --database postgres://u@h/db")
            .unwrap()
            .command
        else {
            panic!("serve")
        };
        assert_eq!(o.queue().workers, 0, "the API only, over a shared store");
    }

    #[test]
    fn worker_needs_a_database() {
        let parse = |s: &str| Cli::try_parse_from(format!("agrivib worker {s}").split_whitespace());
        let Command::Worker(o) = parse("--database postgres://u@h/db --workers 3 --lease-s 2")
            .unwrap()
            .command
        else {
            panic!("worker")
        };
        assert_eq!((o.workers, o.lease_s), (Some(3), 2));
        if std::env::var_os(crate::serve::DATABASE_ENV).is_none() {
            assert_eq!(parse("--workers 3").unwrap_err().exit_code(), 2);
        }
        assert_eq!(
            parse("--database x --workers 0").unwrap_err().exit_code(),
            2
        );
    }

    #[test]
    fn run_needs_a_file_or_a_preset_not_both() {
        let parse = |s: &str| Cli::try_parse_from(format!("agrivib run {s}").split_whitespace());
        assert!(parse("").is_err());
        assert!(parse("a.json --preset x").is_err());
        assert!(parse("a.json").is_ok() && parse("--preset x").is_ok());
    }
}
