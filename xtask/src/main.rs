//! `cargo xtask <task>`: the project's tasks, so that CI and a newcomer run the same steps.
//!
//! - `fmu`: build the FMUs' shipped binaries (zig against glibc 2.28, remapped paths, stripped)
//!   and package `target/fmu/AgriVehicle11Dof.fmu` (FMI 2.0) and
//!   `target/fmu/AgriVehicle11Dof-fmi3.fmu` (FMI 3.0); `--merge OTHER.fmu ...` then adds the
//!   `binaries/` of FMI 2.0 FMUs built on other platforms (`merge BASE.fmu OTHER.fmu ...` alone).
//! - `cross-check`: the FMI cross-check package under `target/cross-check/`.
//! - `test`: install the Debian tools the suites use (curl, jq, binutils, chromium and
//!   chromium-driver, postgresql) when missing, build everything, make `.venv` (numpy, scipy,
//!   fmpy, pytest) if missing, run the Rust tests, the server suites again on PostgreSQL
//!   (`AGRIVIB_TEST_STORE=postgres`), and the Python cross-checks; fail if any suite fails or
//!   runs no test.
//! - `bench`: the benchmarks (model stepping, road synthesis, the FMU's C ABI, fmpy, server,
//!   the job store on SQLite beside PostgreSQL with 1, 2 and 4 workers).
//! - `paper`: regenerate `docs/paper/report.md` and its figures.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Python packages of the test venv, pinned so that a fresh machine gets what CI had.
const PYTHON_REQUIREMENTS: &str = "tests/python/requirements.txt";
const VENV: &str = ".venv";
const FMU_NAME: &str = "AgriVehicle11Dof";
/// The FMI 3.0 FMU's file name (its modelIdentifier, and so its binary's name, is FMU_NAME).
const FMU3_NAME: &str = "AgriVehicle11Dof-fmi3";

fn main() -> ExitCode {
    let task = std::env::args().nth(1).unwrap_or_default();
    let result = match task.as_str() {
        "fmu" => fmu_task(),
        "cross-check" => cross_check(),
        "merge" => merge_task(),
        "test" => test(),
        "bench" => bench(),
        "paper" => paper(),
        _ => Err(
            "usage: cargo xtask <fmu [--merge OTHER.fmu ...]|merge BASE.fmu OTHER.fmu ...|\
             cross-check|test|bench|paper>"
                .to_string(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask {task}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace: this binary's, or `AGRIVIB_XTASK_ROOT` (the reproducibility test packages
/// two clones with one xtask binary).
fn root() -> PathBuf {
    match std::env::var_os("AGRIVIB_XTASK_ROOT") {
        Some(r) => PathBuf::from(r),
        None => Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .unwrap()
            .to_path_buf(),
    }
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

/// The oldest glibc the packaged binary may need: RHEL 8 and Ubuntu 20.04 (2.28, 2.31).
const GLIBC_BASELINE: &str = "2.28";
/// The Rust target of the linux64 binary.
const LINUX64_TARGET: &str = "x86_64-unknown-linux-gnu";

/// The commit time of the sources as an xs:dateTime (UTC), for generationDateAndTime: the same
/// for every clone of one commit. `SOURCE_DATE_EPOCH` wins when set (reproducible-builds.org).
fn source_date() -> Option<String> {
    let epoch = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(e) => e.trim().parse::<i64>().ok()?,
        Err(_) => {
            let out = Command::new("git")
                .args(["log", "-1", "--format=%ct"])
                .current_dir(root())
                .output()
                .ok()?;
            String::from_utf8_lossy(&out.stdout)
                .trim()
                .parse::<i64>()
                .ok()?
        }
    };
    Some(utc_date_time(epoch))
}

/// Seconds since 1970 as `YYYY-MM-DDThh:mm:ssZ` (proleptic Gregorian, no leap seconds).
fn utc_date_time(epoch: i64) -> String {
    let (days, secs) = (epoch.div_euclid(86_400), epoch.rem_euclid(86_400));
    // civil_from_days (H. Hinnant)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// The linker wrapper that links with zig (PyPI `ziglang`, in the venv) against the glibc
/// baseline's symbol versions; rustc's `-lgcc_s` becomes zig's `-lunwind`. It lives in the
/// temporary folder under a name from its text, not in the clone: nothing of the build's
/// configuration may depend on where the sources are.
fn zig_linker(python: &Path) -> Result<PathBuf, String> {
    let text = format!(
        "#!/bin/sh\n# written by `cargo xtask fmu`: link with zig against glibc {GLIBC_BASELINE}\n\
         for a in \"$@\"; do\n  case \"$a\" in\n    -lgcc_s) a=-lunwind ;;\n  esac\n  \
         set -- \"$@\" \"$a\"\n  shift\ndone\n\
         exec \"{}\" -m ziglang cc -target x86_64-linux-gnu.{GLIBC_BASELINE} \"$@\"\n",
        python.display()
    );
    // FNV-1a of the text: the same wrapper for the same venv
    let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    let script = std::env::temp_dir().join(format!("agrivib-fmu-zig-cc-{hash:016x}"));
    if fs::read_to_string(&script).ok().as_deref() != Some(text.as_str()) {
        let partial = script.with_extension(format!("{}.tmp", std::process::id()));
        fs::write(&partial, text).map_err(|e| e.to_string())?;
        // only linux64 builds link with zig; the wrapper is a shell script there
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            fs::set_permissions(&partial, fs::Permissions::from_mode(0o755))
                .map_err(|e| e.to_string())?;
        }
        fs::rename(&partial, &script).map_err(|e| e.to_string())?;
    }
    Ok(script)
}

/// Which FMU a build is for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Fmi {
    V2,
    V3,
}

impl Fmi {
    fn package(self) -> &'static str {
        match self {
            Fmi::V2 => "agrivib-fmu",
            Fmi::V3 => "agrivib-fmu3",
        }
    }

    /// Its own target folder: the two builds compile agrivib-fmu with different features,
    /// and a shared folder would let one build's library replace the other's.
    fn target_folder(self) -> &'static str {
        match self {
            Fmi::V2 => "fmu-build",
            Fmi::V3 => "fmu3-build",
        }
    }

    /// The FMI 3.0 platform tuple of this machine (FMI 2.0's folder is [`platform`]'s).
    fn platform_folder(self) -> &'static str {
        match self {
            Fmi::V2 => platform().0,
            Fmi::V3 => match (std::env::consts::OS, std::env::consts::ARCH) {
                ("windows", _) => "x86_64-windows",
                ("macos", "aarch64") => "aarch64-darwin",
                ("macos", _) => "x86_64-darwin",
                ("linux", "aarch64") => "aarch64-linux",
                _ => "x86_64-linux",
            },
        }
    }

    /// cargo's file name of the library.
    fn library_file(self) -> String {
        let file = platform().2;
        match self {
            Fmi::V2 => file.to_string(),
            Fmi::V3 => file.replace("agrivib_fmu", "agrivib_fmu3"),
        }
    }
}

/// The FMI platform folder, the binary's extension and cargo's file name for this machine.
fn platform() -> (&'static str, &'static str, &'static str) {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("windows", _) => ("win64", "dll", "agrivib_fmu.dll"),
        ("macos", _) => ("darwin64", "dylib", "libagrivib_fmu.dylib"),
        ("linux", "aarch64") => ("aarch64-linux", "so", "libagrivib_fmu.so"),
        _ => ("linux64", "so", "libagrivib_fmu.so"),
    }
}

/// Builds the FMU's binary as it is shipped, in its own target folder (`target/fmu-build`, so
/// that its flags never invalidate the test builds), without debug info and stripped. On
/// linux64 it is linked by zig against glibc 2.28. Returns the library's path.
///
/// No path of the clone may reach the binary or the build's flags: cargo hands rustc the
/// workspace's sources by relative path, the registry's sources are remapped to `/cargo`, and
/// the flags name no clone path (a flag that did, such as a remap of the clone's root, would
/// change every crate's `-C metadata` and with it the code's layout from clone to clone).
fn build_shipped_library(python: &Path, fmi: Fmi) -> Result<PathBuf, String> {
    let root = root();
    let target_dir = root.join("target").join(fmi.target_folder());
    let cargo_home = std::env::var("CARGO_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|_| {
            PathBuf::from(std::env::var("HOME").unwrap_or_default()).join(".cargo")
        });
    let rustflags = format!("--remap-path-prefix={}=/cargo", cargo_home.display());
    let mut build = cargo();
    build
        .args(["build", "--release", "-p", fmi.package()])
        .env("CARGO_TARGET_DIR", &target_dir)
        .env("CARGO_ENCODED_RUSTFLAGS", rustflags)
        .env("CARGO_PROFILE_RELEASE_DEBUG", "0")
        .env("CARGO_PROFILE_RELEASE_STRIP", "symbols")
        .env_remove("RUSTFLAGS");
    let (folder, _, _) = platform();
    let file = fmi.library_file();
    let release = if folder == "linux64" {
        let linker = zig_linker(python)?;
        build
            .args(["--target", LINUX64_TARGET])
            .env("CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_LINKER", &linker);
        target_dir.join(LINUX64_TARGET).join("release")
    } else {
        target_dir.join("release")
    };
    run(
        build,
        "build the FMU library (remapped paths, stripped; linux64: zig, glibc 2.28)",
    )?;
    Ok(release.join(file))
}

/// Builds the shipped binaries and writes both .fmu archives (fixed entry order, times and
/// permissions: the same bytes from every clone of a commit). Returns the FMI 2.0 FMU's path
/// (the FMI 3.0 one is [`fmu3_path`]).
fn package_fmu() -> Result<PathBuf, String> {
    let path = package_fmu2()?;
    package_fmu3()?;
    Ok(path)
}

/// `target/fmu/AgriVehicle11Dof-fmi3.fmu`.
fn fmu3_path() -> PathBuf {
    root()
        .join("target")
        .join("fmu")
        .join(format!("{FMU3_NAME}.fmu"))
}

/// The FMI 3.0 FMU: its modelDescription.xml (dated like the FMI 2.0 one) and its binary under
/// `binaries/<platform tuple>/` (not committed: its XML follows the table as the FMI 2.0 one's
/// does, and `fmu/tests` check it against the table).
fn package_fmu3() -> Result<PathBuf, String> {
    let python = ensure_venv()?;
    let library = build_shipped_library(&python, Fmi::V3)?;
    let binary = fs::read(&library).map_err(|e| format!("{}: {e}", library.display()))?;
    let xml = match source_date() {
        Some(date) => agrivib_fmu::model_description3_xml_dated(&date),
        None => agrivib_fmu::model_description3_xml(),
    };
    let path = fmu3_path();
    fs::create_dir_all(path.parent().unwrap()).map_err(|e| e.to_string())?;
    let entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes()),
        (
            format!(
                "binaries/{}/{FMU_NAME}.{}",
                Fmi::V3.platform_folder(),
                platform().1
            ),
            binary,
        ),
    ];
    write_archive(&path, &entries)?;
    Ok(path)
}

/// The FMI 2.0 FMU.
fn package_fmu2() -> Result<PathBuf, String> {
    let python = ensure_venv()?;
    let library = build_shipped_library(&python, Fmi::V2)?;
    let root = root();
    let binary = fs::read(&library).map_err(|e| format!("{}: {e}", library.display()))?;
    let xml = agrivib_fmu::model_description_xml();
    let docs = agrivib_fmu::documentation_html();
    let committed = root.join("modelDescription").join("modelDescription.xml");
    fs::create_dir_all(committed.parent().unwrap()).map_err(|e| e.to_string())?;
    if fs::read_to_string(&committed).ok().as_deref() != Some(xml.as_str()) {
        fs::write(&committed, &xml).map_err(|e| e.to_string())?;
        eprintln!("xtask: updated {}", committed.display());
    }
    let packaged_xml = match source_date() {
        Some(date) => agrivib_fmu::model_description_xml_dated(&date),
        None => {
            eprintln!("xtask: no commit time (not a git checkout?): generationDateAndTime omitted");
            xml
        }
    };
    let out_dir = root.join("target").join("fmu");
    fs::create_dir_all(&out_dir).map_err(|e| e.to_string())?;
    let path = out_dir.join(format!("{FMU_NAME}.fmu"));
    let entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), packaged_xml.into_bytes()),
        (
            format!("binaries/{}/{FMU_NAME}.{}", platform().0, platform().1),
            binary,
        ),
        ("documentation/index.html".into(), docs.into_bytes()),
        (
            "documentation/vehicle.svg".into(),
            fs::read(root.join("docs").join("fmu-vehicle.svg")).map_err(|e| e.to_string())?,
        ),
    ];
    write_archive(&path, &entries)?;
    Ok(path)
}

/// Writes a zip archive of `entries` in their order, deflated, with the zip format's earliest
/// time (1980-01-01 00:00) and mode 0644 on every entry.
fn write_archive(path: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), String> {
    let file = fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options)
            .map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}

/// Every entry of a zip archive, in its order.
fn read_archive(path: &Path) -> Result<Vec<(String, Vec<u8>)>, String> {
    let file = fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).map_err(|e| e.to_string())?;
        if entry.is_dir() {
            continue;
        }
        let name = entry.name().map_err(|e| e.to_string())?.to_string();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut entry, &mut bytes).map_err(|e| e.to_string())?;
        out.push((name, bytes));
    }
    Ok(out)
}

/// `cargo xtask fmu --merge A.fmu B.fmu ...`: adds the `binaries/<platform>/` of FMUs built
/// natively elsewhere (win64, darwin64, aarch64-linux) to `target/fmu/AgriVehicle11Dof.fmu`,
/// after checking that their modelDescription.xml is this one's (generationDateAndTime
/// aside: each machine stamps its own build). A platform already present is refused unless
/// its binary is the same bytes.
fn merge_fmus(base: &Path, others: &[PathBuf]) -> Result<(), String> {
    let strip_date = |xml: &[u8]| -> String {
        let text = String::from_utf8_lossy(xml).into_owned();
        match text.find(" generationDateAndTime=\"") {
            Some(at) => {
                let end = text[at + 24..]
                    .find('"')
                    .map_or(text.len(), |e| at + 24 + e + 1);
                format!("{}{}", &text[..at], &text[end..])
            }
            None => text,
        }
    };
    let mut entries = read_archive(base)?;
    let xml_of = |entries: &[(String, Vec<u8>)], what: &Path| {
        entries
            .iter()
            .find(|(n, _)| n == "modelDescription.xml")
            .map(|(_, b)| strip_date(b))
            .ok_or_else(|| format!("{}: no modelDescription.xml", what.display()))
    };
    let base_xml = xml_of(&entries, base)?;
    for other in others {
        let theirs = read_archive(other)?;
        if xml_of(&theirs, other)? != base_xml {
            return Err(format!(
                "{}: its modelDescription.xml differs from {}'s: not the same FMU",
                other.display(),
                base.display()
            ));
        }
        for (name, bytes) in theirs {
            if !name.starts_with("binaries/") {
                continue;
            }
            match entries.iter().find(|(n, _)| *n == name) {
                Some((_, mine)) if *mine == bytes => {}
                Some(_) => {
                    return Err(format!(
                        "{}: {name} is already in {} with other bytes",
                        other.display(),
                        base.display()
                    ))
                }
                None => {
                    eprintln!("xtask: merged {name} from {}", other.display());
                    entries.push((name, bytes));
                }
            }
        }
    }
    // binaries in a fixed order, so that a merge of the same inputs is the same bytes
    entries.sort_by(|a, b| {
        let rank = |n: &str| if n == "modelDescription.xml" { 0 } else { 1 };
        (rank(&a.0), a.0.as_str()).cmp(&(rank(&b.0), b.0.as_str()))
    });
    write_archive(base, &entries)
}

/// `cargo xtask fmu [--merge OTHER.fmu ...]`.
fn fmu_task() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(2).collect();
    let path = package_fmu()?;
    match args.first().map(String::as_str) {
        None => {}
        Some("--merge") if args.len() > 1 => {
            let others: Vec<PathBuf> = args[1..].iter().map(PathBuf::from).collect();
            merge_fmus(&path, &others)?;
        }
        Some(other) => return Err(format!("unknown argument `{other}` (--merge A.fmu ...)")),
    }
    println!("wrote {}", path.display());
    println!("wrote {}", fmu3_path().display());
    Ok(())
}

/// `cargo xtask merge BASE.fmu OTHER.fmu ...`: the merge of `fmu --merge` into an existing
/// archive, without packaging first (CI's merge job, which has the FMUs already).
fn merge_task() -> Result<(), String> {
    let args: Vec<PathBuf> = std::env::args().skip(2).map(PathBuf::from).collect();
    if args.len() < 2 {
        return Err("usage: cargo xtask merge BASE.fmu OTHER.fmu ...".into());
    }
    merge_fmus(&args[0], &args[1..])?;
    println!("wrote {}", args[0].display());
    Ok(())
}

/// `cargo xtask cross-check`: the FMI cross-check layout under `target/cross-check/`
/// (`fmus/2.0/cs/linux64/agrivib/<version>/AgriVehicle11Dof/`), written by
/// `tests/python/cross_check.py` from the packaged FMU and the independent numpy model.
fn cross_check() -> Result<(), String> {
    let fmu = package_fmu()?;
    let python = ensure_venv()?;
    let out = root().join("target").join("cross-check");
    let mut make = Command::new(&python);
    make.arg(root().join("tests/python/cross_check.py"))
        .arg(&fmu)
        .arg(&out)
        .arg(env!("CARGO_PKG_VERSION"))
        .current_dir(root());
    run(make, "write the cross-check package")?;
    println!("wrote {}", out.display());
    Ok(())
}

fn venv_python() -> PathBuf {
    root().join(VENV).join("bin").join("python")
}

/// Commands the suites run, and the Debian package of each: the README sessions use curl and
/// jq (`tests/tests/readme.rs`); the packaging test reads the binary's symbol versions with
/// `objdump -T` (binutils); the browser test drives headless Chromium through chromedriver
/// (`tests/tests/web_browser.rs`).
const DEBIAN_TOOLS: [(&str, &str); 5] = [
    ("curl", "curl"),
    ("jq", "jq"),
    ("objdump", "binutils"),
    ("chromium", "chromium"),
    ("chromedriver", "chromium-driver"),
];

/// The server suites run a second time with the PostgreSQL store (the first run, with the
/// workspace's tests, is on SQLite); the store tests of the SQLite file itself (its lock,
/// integrity checks, disk, VACUUM and quota) are SQLite's only, and `cluster.rs` is
/// PostgreSQL's.
const POSTGRES_SUITES: [&str; 5] = [
    "http",
    "http_restart",
    "server_cancel",
    "server_cost",
    "store_storage",
];

/// Whether PostgreSQL's `initdb` is there (on PATH or in Debian's /usr/lib/postgresql/*/bin),
/// as the tests' cluster harness looks for it.
fn has_initdb() -> bool {
    let on_path = Command::new("sh")
        .args(["-c", "command -v initdb"])
        .output()
        .is_ok_and(|o| o.status.success());
    on_path
        || fs::read_dir("/usr/lib/postgresql")
            .map(|entries| {
                entries
                    .flatten()
                    .any(|e| e.path().join("bin").join("initdb").exists())
            })
            .unwrap_or(false)
}

/// Installs Debian's postgresql when initdb is missing, as root with apt; otherwise fails
/// saying what to install (no test is skipped for want of a database).
fn ensure_postgres() -> Result<(), String> {
    if has_initdb() {
        return Ok(());
    }
    let apt = Command::new("sh")
        .args(["-c", "command -v apt-get"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !is_root() || !apt {
        return Err(
            "PostgreSQL's initdb is missing and cannot be installed here (needs root and apt): \
             install PostgreSQL 13 or newer (Debian: apt-get install postgresql), or set \
             AGRIVIB_PG_BIN to the directory holding initdb"
                .into(),
        );
    }
    let mut install = Command::new("sh");
    install.args([
        "-c",
        "apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q postgresql",
    ]);
    run(install, "install postgresql from Debian's packages")?;
    if has_initdb() {
        Ok(())
    } else {
        Err("postgresql installed, but no initdb in /usr/lib/postgresql/*/bin".into())
    }
}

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

/// Makes `.venv` with the pinned requirements unless it already has them
/// (`AGRIVIB_XTASK_PYTHON` names one to use instead).
fn ensure_venv() -> Result<PathBuf, String> {
    if let Some(python) = std::env::var_os("AGRIVIB_XTASK_PYTHON") {
        return Ok(PathBuf::from(python));
    }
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
        .env("AGRIVIB_FMU3", fmu3_path())
        .env(
            "AGRIVIB_FMU_LIBRARY",
            target.join("release").join("libagrivib_fmu.so"),
        )
        .env("AGRIVIB_PYTHON", python)
        .env("AGRIVIB_BIN", target.join("release").join("agrivib"))
        .env("AGRIVIB_ROOT", root())
        // fmu_packaging's two-clone build (a few minutes)
        .env("AGRIVIB_REPRODUCIBLE", "1");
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
    ensure_postgres()?;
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
    let mut on_postgres = cargo();
    on_postgres.args(["test", "--release", "-p", "agrivib-tests"]);
    for suite in POSTGRES_SUITES {
        on_postgres.args(["--test", suite]);
    }
    suite_env(&mut on_postgres, &fmu, &python);
    on_postgres.env("AGRIVIB_TEST_STORE", "postgres");
    let out = run_captured(on_postgres, "the server suites on PostgreSQL")?;
    let postgres_passed = cargo_tests_passed(&out);
    if postgres_passed == 0 {
        return Err("the server suites on PostgreSQL ran no test".into());
    }

    let mut pytest = Command::new(&python);
    pytest
        .args(["-m", "pytest", "-q", "tests/python"])
        .current_dir(root());
    suite_env(&mut pytest, &fmu, &python);
    // pytest exits 5 when it collects no test: that is a failure here too.
    run(pytest, "Python cross-checks")?;
    println!(
        "xtask test: {rust_passed} Rust tests passed, {postgres_passed} again on PostgreSQL; \
         Python cross-checks passed"
    );
    Ok(())
}

fn bench() -> Result<(), String> {
    // The cluster benchmark runs a PostgreSQL cluster of its own.
    ensure_postgres()?;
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
