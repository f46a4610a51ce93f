//! The packaged FMU as it ships (issue 11, packaging): a binary that loads on glibc 2.28,
//! stripped, naming no build machine's paths; a dated modelDescription that names its tool;
//! `cargo xtask fmu --merge`; and the same bytes from two clones of one commit.

use agrivib_tests::fmi::{self, TempDir};
use std::path::{Path, PathBuf};
use std::process::Command;

/// RHEL 8 and Ubuntu 20.04 ship glibc 2.28 and 2.31: no symbol may need a newer version.
const GLIBC_BASELINE: (u32, u32) = (2, 28);

/// The GLIBC_x.y versions the binary's dynamic symbols need, from `objdump -T`.
fn glibc_versions(library: &Path) -> Vec<(u32, u32, String)> {
    let out = Command::new("objdump")
        .arg("-T")
        .arg(library)
        .output()
        .expect("objdump (binutils; `cargo xtask test` installs it when missing)");
    assert!(out.status.success(), "objdump -T failed");
    let text = String::from_utf8_lossy(&out.stdout);
    let mut versions = Vec::new();
    for line in text.lines() {
        let Some(at) = line.find("GLIBC_") else {
            continue;
        };
        let version: String = line[at + 6..]
            .chars()
            .take_while(|c| c.is_ascii_digit() || *c == '.')
            .collect();
        let mut parts = version.split('.').map(|p| p.parse::<u32>().unwrap_or(0));
        let (major, minor) = (parts.next().unwrap_or(0), parts.next().unwrap_or(0));
        let symbol = line.split_whitespace().last().unwrap_or("").to_string();
        versions.push((major, minor, symbol));
    }
    versions
}

#[test]
fn the_shipped_binary_needs_no_glibc_newer_than_2_28() {
    let library = &fmi::unpacked().library;
    let versions = glibc_versions(library);
    assert!(!versions.is_empty(), "no GLIBC symbol versions read");
    let newer: Vec<String> = versions
        .iter()
        .filter(|(major, minor, _)| (*major, *minor) > GLIBC_BASELINE)
        .map(|(major, minor, symbol)| format!("{symbol} (GLIBC_{major}.{minor})"))
        .collect();
    assert!(
        newer.is_empty(),
        "symbols newer than GLIBC_{}.{}: {newer:?}",
        GLIBC_BASELINE.0,
        GLIBC_BASELINE.1
    );
}

#[test]
fn the_shipped_binary_is_stripped_and_names_no_build_path() {
    let library = &fmi::unpacked().library;
    let out = Command::new("objdump")
        .arg("-h")
        .arg(library)
        .output()
        .expect("objdump");
    let sections = String::from_utf8_lossy(&out.stdout);
    for section in [".debug_info", ".debug_line", ".symtab"] {
        assert!(
            !sections.contains(&format!(" {section} ")),
            "the binary has a {section} section: not stripped"
        );
    }
    let bytes = std::fs::read(library).unwrap();
    let contains = |needle: &str| bytes.windows(needle.len()).any(|w| w == needle.as_bytes());
    let root = fmi::workspace();
    for path in [
        root.display().to_string(),
        std::env::var("HOME").unwrap_or_else(|_| "/root".into()) + "/.cargo",
    ] {
        assert!(!contains(&path), "the binary names the build path {path}");
    }
    let size = bytes.len();
    assert!(size < 4_000_000, "the stripped binary is {size} bytes");
}

#[test]
fn the_model_description_is_dated_and_names_its_tool() {
    let xml = &fmi::unpacked().model_description;
    let root_tag = &xml[xml.find("<fmiModelDescription").unwrap()..];
    let root_tag = &root_tag[..root_tag.find('>').unwrap()];
    assert!(
        root_tag.contains("generationTool=\"agrivib-fmu "),
        "{root_tag}"
    );
    let at = root_tag
        .find("generationDateAndTime=\"")
        .expect("generationDateAndTime")
        + 23;
    let date = &root_tag[at..at + 20];
    // xs:dateTime in UTC: YYYY-MM-DDThh:mm:ssZ
    let shape: String = date
        .chars()
        .map(|c| if c.is_ascii_digit() { 'd' } else { c })
        .collect();
    assert_eq!(shape, "dddd-dd-ddTdd:dd:ddZ", "{date}");
}

fn xtask_binary() -> PathBuf {
    let path = fmi::workspace().join("target/release/xtask");
    assert!(
        path.exists(),
        "{} missing: run `cargo xtask fmu` first (it builds the xtask binary)",
        path.display()
    );
    path
}

fn entries(fmu: &Path) -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(fmu).unwrap();
    let mut archive = zip::ZipArchive::new(file).unwrap();
    (0..archive.len())
        .map(|i| {
            let mut e = archive.by_index(i).unwrap();
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut e, &mut bytes).unwrap();
            (e.name().unwrap().to_string(), bytes)
        })
        .collect()
}

fn write_fmu(path: &Path, entries: &[(String, Vec<u8>)]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), zip::write::SimpleFileOptions::default())
            .unwrap();
        std::io::Write::write_all(&mut zip, bytes).unwrap();
    }
    zip.finish().unwrap();
}

/// The machines here build linux64 only: a second linux64 build renamed to
/// `binaries/aarch64-linux/` stands for an FMU built natively on another platform.
#[test]
fn merge_adds_other_platforms_binaries_and_refuses_another_fmu() {
    let dir = TempDir::new("merge");
    let root = dir.0.join("ws");
    std::fs::create_dir_all(root.join("target/fmu")).unwrap();
    let base = root.join("target/fmu/AgriVehicle11Dof.fmu");
    let original = entries(&fmi::fmu_path());
    let other: Vec<(String, Vec<u8>)> = original
        .iter()
        .map(|(n, b)| {
            (
                n.replace("binaries/linux64/", "binaries/aarch64-linux/"),
                b.clone(),
            )
        })
        .collect();
    let other_path = dir.0.join("other.fmu");
    write_fmu(&other_path, &other);
    // a foreign FMU: another modelDescription
    let foreign: Vec<(String, Vec<u8>)> = other
        .iter()
        .map(|(n, b)| {
            let b = if n == "modelDescription.xml" {
                String::from_utf8_lossy(b)
                    .replace("modelName=\"AgriVehicle11Dof\"", "modelName=\"Other\"")
                    .into_bytes()
            } else {
                b.clone()
            };
            (n.clone(), b)
        })
        .collect();
    let foreign_path = dir.0.join("foreign.fmu");
    write_fmu(&foreign_path, &foreign);

    // `cargo xtask fmu --merge` packages first: point it at a workspace whose package step
    // is the committed one by running it on the real workspace, then merging into a copy.
    std::fs::copy(fmi::fmu_path(), &base).unwrap();
    let merge = |others: &[&Path]| {
        Command::new(xtask_binary())
            .arg("merge")
            .arg(&base)
            .args(others)
            .output()
            .expect("run xtask")
    };
    let out = merge(&[&other_path]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let merged = entries(&base);
    let names: Vec<&str> = merged.iter().map(|(n, _)| n.as_str()).collect();
    assert!(
        names.contains(&"binaries/linux64/AgriVehicle11Dof.so"),
        "{names:?}"
    );
    assert!(
        names.contains(&"binaries/aarch64-linux/AgriVehicle11Dof.so"),
        "{names:?}"
    );
    assert_eq!(names[0], "modelDescription.xml");
    let out = merge(&[&foreign_path]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("differs"));
}

/// Two clones of this commit in folders of different names and depths, packaged with the same
/// xtask binary: the `.fmu` is the same bytes. The dependencies' build is shared (their
/// sources are the registry's, the same path in both); the workspace's crates, whose paths
/// differ, are rebuilt in each clone. Takes a few minutes: set AGRIVIB_REPRODUCIBLE=1
/// (`cargo xtask test` does).
#[test]
fn two_clones_package_the_same_bytes() {
    if std::env::var_os("AGRIVIB_REPRODUCIBLE").is_none() {
        eprintln!("two_clones_package_the_same_bytes: AGRIVIB_REPRODUCIBLE not set, not run");
        return;
    }
    let workspace = fmi::workspace();
    let dir = TempDir::new("repro");
    let clones = [dir.0.join("a"), dir.0.join("second-clone").join("deeper")];
    let python = std::env::var("AGRIVIB_PYTHON").expect("AGRIVIB_PYTHON (the venv's python)");
    let mut packages = Vec::new();
    for clone in &clones {
        std::fs::create_dir_all(clone.parent().unwrap()).unwrap();
        let status = Command::new("git")
            .args(["clone", "--quiet", "--local"])
            .arg(&workspace)
            .arg(clone)
            .status()
            .unwrap();
        assert!(status.success(), "git clone");
        // the dependencies as built for the shipped binaries (FMI 2.0 and FMI 3.0, each in
        // its own folder); the workspace crates rebuilt
        let target = clone.join("target");
        std::fs::create_dir_all(&target).unwrap();
        for (folder, packages) in [
            ("fmu-build", &["agrivib-model", "agrivib-fmu"][..]),
            (
                "fmu3-build",
                &["agrivib-model", "agrivib-fmu", "agrivib-fmu3"][..],
            ),
        ] {
            let shared = workspace.join("target").join(folder);
            if !shared.exists() {
                continue;
            }
            let status = Command::new("cp")
                .args(["-a"])
                .arg(&shared)
                .arg(target.join(folder))
                .status()
                .unwrap();
            assert!(status.success(), "copy the dependency build");
            let mut clean = Command::new("cargo");
            clean.args(["clean", "--release", "--target", "x86_64-unknown-linux-gnu"]);
            for p in packages {
                clean.args(["-p", p]);
            }
            let status = clean
                .env("CARGO_TARGET_DIR", target.join(folder))
                .current_dir(clone)
                .status()
                .unwrap();
            assert!(status.success(), "cargo clean the workspace crates");
        }
        let out = Command::new(xtask_binary())
            .arg("fmu")
            .env("AGRIVIB_XTASK_ROOT", clone)
            .env("AGRIVIB_XTASK_PYTHON", &python)
            .current_dir(clone)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "xtask fmu in {}: {}",
            clone.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        packages.push([
            std::fs::read(clone.join("target/fmu/AgriVehicle11Dof.fmu")).unwrap(),
            std::fs::read(clone.join("target/fmu/AgriVehicle11Dof-fmi3.fmu")).unwrap(),
        ]);
    }
    for (k, name) in ["AgriVehicle11Dof.fmu", "AgriVehicle11Dof-fmi3.fmu"]
        .iter()
        .enumerate()
    {
        assert!(
            packages[0][k] == packages[1][k],
            "the two clones packaged different {name} ({} and {} bytes)",
            packages[0][k].len(),
            packages[1][k].len()
        );
    }
}
