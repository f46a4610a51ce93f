//! `cargo xtask <task>`: the project's tasks, so that CI and a newcomer run the same steps.
//!
//! - `fmu`: build the FMU and package `target/fmu/AgriVehicle11Dof.fmu`.
//! - `test`: build everything, make `.venv` (numpy, scipy, fmpy, pytest) if missing, run the
//!   Rust tests and the Python cross-checks; fail if any suite fails or runs no test.
//! - `bench`: the benchmarks (model stepping, road synthesis, the FMU's C ABI, fmpy, server).
//! - `paper`: regenerate `docs/paper/report.md` and its figures.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Python packages of the test venv, pinned so that a fresh machine gets what CI had.
const PYTHON_REQUIREMENTS: &str = "tests/python/requirements.txt";
const VENV: &str = ".venv";
const FMU_NAME: &str = "AgriVehicle11Dof";

fn main() -> ExitCode {
    let task = std::env::args().nth(1).unwrap_or_default();
    let result = match task.as_str() {
        "fmu" => package_fmu().map(|p| println!("wrote {}", p.display())),
        "test" => test(),
        "bench" => bench(),
        "paper" => paper(),
        _ => Err("usage: cargo xtask <fmu|test|bench|paper>".to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask {task}: {e}");
            ExitCode::FAILURE
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

/// Runs a command, failing with its description when it fails; returns its stdout+stderr
/// when `capture`, echoing it.
fn run(mut cmd: Command, what: &str) -> Result<(), String> {
    eprintln!("xtask: {what}");
    let status = cmd.status().map_err(|e| format!("{what}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

fn run_captured(mut cmd: Command, what: &str) -> Result<String, String> {
    eprintln!("xtask: {what}");
    let out = cmd.output().map_err(|e| format!("{what}: {e}"))?;
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    print!("{text}");
    std::io::stdout().flush().ok();
    if out.status.success() {
        Ok(text)
    } else {
        Err(format!("{what} failed ({})", out.status))
    }
}

/// Builds the cdylib in release mode and writes the .fmu archive.
fn package_fmu() -> Result<PathBuf, String> {
    let mut build = cargo();
    build.args(["build", "--release", "-p", "agrivib-fmu"]);
    run(build, "build the FMU library")?;
    let root = root();
    let target = std::env::var("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| root.join("target"));
    let library = target.join("release").join("libagrivib_fmu.so");
    let binary = fs::read(&library).map_err(|e| format!("{}: {e}", library.display()))?;
    let xml = agrivib_fmu::model_description_xml();
    let docs = agrivib_fmu::documentation_html();
    let committed = root.join("modelDescription").join("modelDescription.xml");
    fs::create_dir_all(committed.parent().unwrap()).map_err(|e| e.to_string())?;
    if fs::read_to_string(&committed).ok().as_deref() != Some(xml.as_str()) {
        fs::write(&committed, &xml).map_err(|e| e.to_string())?;
        eprintln!("xtask: updated {}", committed.display());
    }
    let out_dir = target.join("fmu");
    fs::create_dir_all(&out_dir).map_err(|e| e.to_string())?;
    let path = out_dir.join(format!("{FMU_NAME}.fmu"));
    let file = fs::File::create(&path).map_err(|e| e.to_string())?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (format!("binaries/linux64/{FMU_NAME}.so"), &binary),
        ("documentation/index.html".into(), docs.as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(path)
}

fn venv_python() -> PathBuf {
    root().join(VENV).join("bin").join("python")
}

/// Commands the suites run, and the Debian package of each: the README sessions use curl and
/// jq (`tests/tests/readme.rs`).
const DEBIAN_TOOLS: [(&str, &str); 2] = [("curl", "curl"), ("jq", "jq")];

/// Installs the Debian packages of the tools that are missing (as root, or through sudo), so
/// that no suite is skipped for want of one.
fn ensure_tools() -> Result<(), String> {
    let on_path = |tool: &str| {
        Command::new("sh")
            .args(["-c", &format!("command -v {tool}")])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let missing: Vec<&str> = DEBIAN_TOOLS
        .iter()
        .filter(|(tool, _)| !on_path(tool))
        .map(|(_, package)| *package)
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let sudo = if is_root() { "" } else { "sudo " };
    let script = format!(
        "{sudo}apt-get update -q && DEBIAN_FRONTEND=noninteractive {sudo}apt-get install -y -q {}",
        missing.join(" ")
    );
    let mut install = Command::new("sh");
    install.args(["-c", &script]);
    run(
        install,
        &format!("install {} from Debian's packages", missing.join(", ")),
    )
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Makes `.venv` with the pinned requirements unless it already has them.
fn ensure_venv() -> Result<PathBuf, String> {
    let python = venv_python();
    let stamp = root().join(VENV).join("requirements.installed");
    let wanted = fs::read_to_string(root().join(PYTHON_REQUIREMENTS)).map_err(|e| e.to_string())?;
    if python.exists() && fs::read_to_string(&stamp).ok().as_deref() == Some(wanted.as_str()) {
        return Ok(python);
    }
    if !python.exists() {
        let mut make = Command::new("python3");
        make.args(["-m", "venv", VENV]).current_dir(root());
        run(make, "create the Python venv")?;
    }
    let mut pip = Command::new(&python);
    pip.args([
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
        "-r",
        PYTHON_REQUIREMENTS,
    ])
    .current_dir(root());
    run(pip, "install the Python test requirements")?;
    fs::write(&stamp, wanted).map_err(|e| e.to_string())?;
    Ok(python)
}

/// The environment every suite gets: where the FMU, the venv's Python and the server are.
fn suite_env(cmd: &mut Command, fmu: &Path, python: &Path) {
    let target = root().join("target");
    cmd.env("AGRIVIB_FMU", fmu)
        .env(
            "AGRIVIB_FMU_LIBRARY",
            target.join("release").join("libagrivib_fmu.so"),
        )
        .env("AGRIVIB_PYTHON", python)
        .env("AGRIVIB_BIN", target.join("release").join("agrivib"))
        .env("AGRIVIB_ROOT", root());
}

/// Sums the "N passed" of every cargo test result line.
fn cargo_tests_passed(output: &str) -> usize {
    output
        .lines()
        .filter_map(|l| l.trim().strip_prefix("test result: ok. "))
        .filter_map(|rest| rest.split(' ').next()?.parse::<usize>().ok())
        .sum()
}

fn test() -> Result<(), String> {
    ensure_tools()?;
    let fmu = package_fmu()?;
    let mut build = cargo();
    build.args(["build", "--release", "--workspace", "--all-targets"]);
    run(build, "build the workspace")?;
    let python = ensure_venv()?;

    let mut rust = cargo();
    rust.args(["test", "--release", "--workspace"]);
    suite_env(&mut rust, &fmu, &python);
    let out = run_captured(rust, "Rust tests")?;
    let rust_passed = cargo_tests_passed(&out);
    if rust_passed == 0 {
        return Err("the Rust suites ran no test".into());
    }

    let mut pytest = Command::new(&python);
    pytest
        .args(["-m", "pytest", "-q", "tests/python"])
        .current_dir(root());
    suite_env(&mut pytest, &fmu, &python);
    // pytest exits 5 when it collects no test: that is a failure here too.
    run(pytest, "Python cross-checks")?;
    println!("xtask test: {rust_passed} Rust tests passed; Python cross-checks passed");
    Ok(())
}

fn bench() -> Result<(), String> {
    let fmu = package_fmu()?;
    let mut server = cargo();
    server.args(["build", "--release", "-p", "agrivib"]);
    run(server, "build the server")?;
    let python = ensure_venv()?;
    let mut benches = cargo();
    benches.args(["bench", "-p", "agrivib-tests"]);
    suite_env(&mut benches, &fmu, &python);
    run(benches, "benchmarks")?;
    let script = root().join("tests/python/bench_fmpy.py");
    if script.exists() {
        let mut py = Command::new(&python);
        py.arg(script).current_dir(root());
        suite_env(&mut py, &fmu, &python);
        run(py, "fmpy benchmark")?;
    }
    Ok(())
}

fn paper() -> Result<(), String> {
    let mut report = cargo();
    report.args([
        "run",
        "--release",
        "-q",
        "-p",
        "agrivib",
        "--",
        "paper",
        "docs/paper",
    ]);
    run(report, "write the paper report")
}
