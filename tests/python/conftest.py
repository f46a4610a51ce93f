"""Shared fixtures of the Python cross-checks.

- `repo_root`: `AGRIVIB_ROOT`, else the directory two levels above this file.
- `fmu_path`: `AGRIVIB_FMU`, else `<repo>/target/fmu/AgriVehicle11Dof.fmu`. A missing FMU is a
  failure with the command that builds it, never a silent skip: a suite that does not run the
  FMU must not pass as if it had.
- `simulate_cli`: runs `model/examples/simulate_cli.rs` on a JSON document and returns the
  decoded result (built once per session with cargo from `CARGO`, else `cargo` on the PATH, in
  the repository root; the same as `cargo run --release -q -p agrivib-model --example
  simulate_cli < document.json`).
- `agrivib_server`: one `agrivib serve --addr 127.0.0.1:0 --workers 2` per session on a temporary
  data dir (binary `AGRIVIB_BIN`, else `<repo>/target/release/agrivib`; see server.py); a
  missing binary is a failure with the command that builds it.

Run from the repository root: `python -m pytest -q tests/python`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

FMU_NAME = "AgriVehicle11Dof"
# A cargo build of the example on a cold cache takes minutes; a run of it seconds.
CARGO_TIMEOUT_S = 1800


def root_dir() -> Path:
    env = os.environ.get("AGRIVIB_ROOT")
    return Path(env).resolve() if env else Path(__file__).resolve().parents[2]


def fmu_file() -> Path:
    env = os.environ.get("AGRIVIB_FMU")
    return Path(env).resolve() if env else root_dir() / "target" / "fmu" / f"{FMU_NAME}.fmu"


def require_fmu() -> Path:
    """The FMU's path; fails the calling test (not skips) when it is not there."""
    path = fmu_file()
    if not path.is_file():
        pytest.fail(
            f"the FMU {path} does not exist: build it with `cargo xtask fmu` in {root_dir()} "
            f"or point AGRIVIB_FMU at it",
            pytrace=False,
        )
    return path


def cargo() -> str:
    return os.environ.get("CARGO", "cargo")


_simulate_cli_executable: str | None = None


def simulate_cli_executable() -> str:
    """Builds the example once per session (`cargo build --release -p agrivib-model --example
    simulate_cli`, what `cargo run` would do) and returns the executable cargo reports, so that
    each run does not wait on cargo's build lock while other builds share the target dir."""
    global _simulate_cli_executable
    if _simulate_cli_executable is None:
        done = subprocess.run(
            [cargo(), "build", "--release", "-q", "-p", "agrivib-model", "--example", "simulate_cli",
             "--message-format=json"],
            capture_output=True, text=True, cwd=root_dir(), timeout=CARGO_TIMEOUT_S,
        )
        if done.returncode != 0:
            raise RuntimeError(f"building simulate_cli failed: {done.stderr.strip()}")
        for line in done.stdout.splitlines():
            message = json.loads(line)
            if message.get("reason") == "compiler-artifact" and message.get("executable") \
                    and message["target"]["name"] == "simulate_cli":
                _simulate_cli_executable = message["executable"]
        if _simulate_cli_executable is None:
            raise RuntimeError("cargo built simulate_cli but reported no executable")
    return _simulate_cli_executable


def run_simulate_cli(document: dict) -> dict:
    """The model's stepper on `document` (see simulate_cli.rs); raises with its stderr."""
    # json.dumps writes floats with repr(), the shortest text of the double, and serde_json is
    # built with `float_roundtrip` (workspace Cargo.toml), so the CLI reads the same doubles;
    # the output is exact too (ryu writes the shortest round-trip text, Python reads it
    # correctly rounded).
    done = subprocess.run(
        [simulate_cli_executable()],
        input=json.dumps(document),
        capture_output=True,
        text=True,
        cwd=root_dir(),
        timeout=CARGO_TIMEOUT_S,
    )
    if done.returncode != 0:
        raise RuntimeError(f"simulate_cli exited {done.returncode}: {done.stderr.strip()}")
    return json.loads(done.stdout)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return root_dir()


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    return require_fmu()


@pytest.fixture(scope="session")
def simulate_cli():
    return run_simulate_cli


@pytest.fixture(scope="session")
def agrivib_server(tmp_path_factory):
    from server import AgrivibServer, ServerError, agrivib_binary

    binary = agrivib_binary(root_dir())
    if not binary.is_file():
        pytest.fail(
            f"the server binary {binary} does not exist: build it with `cargo build --release "
            f"-p agrivib` in {root_dir()} or point AGRIVIB_BIN at it",
            pytrace=False,
        )
    server = AgrivibServer(binary, tmp_path_factory.mktemp("agrivib-serve") / "data")
    try:
        server.start()
    except ServerError as error:
        pytest.fail(str(error), pytrace=False)
    try:
        yield server
    finally:
        server.stop()
