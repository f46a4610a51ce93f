# Builds the FMU natively on Linux, Windows and macOS and merges the binaries into one
# AgriVehicle11Dof.fmu (cargo xtask merge checks that every modelDescription.xml is the
# same). The Linux job also runs the FMU's suites.
#
# Not run by this project's CI (.ci/run, Linux only): the Windows and macOS jobs have never
# run. FMI 2.0's darwin64 is x86_64 macOS, hence an Intel runner (macos-14 is arm64).
name: fmu

on:
  push:
    branches: [main]
  pull_request:
  workflow_dispatch:

jobs:
  build:
    strategy:
      fail-fast: false
      matrix:
        include:
          - os: ubuntu-22.04
            platform: linux64
          - os: windows-2022
            platform: win64
          - os: macos-15-intel
            platform: darwin64
    runs-on: ${{ matrix.os }}
    timeout-minutes: 45
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@1.89
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Python venv for the packaging (zig on Linux)
        shell: bash
        run: |
          python -m venv .venv
          if [ -x .venv/Scripts/python.exe ]; then PY=.venv/Scripts/python.exe; else PY=.venv/bin/python; fi
          $PY -m pip install -r tests/python/requirements.txt
          # the interpreter's own path: a native path on Windows too (bash's $PWD is /d/a/...)
          echo "AGRIVIB_XTASK_PYTHON=$($PY -c 'import sys; print(sys.executable)')" >> "$GITHUB_ENV"
      - name: Package
        run: cargo xtask fmu
      - name: FMU suites (Linux)
        if: matrix.platform == 'linux64'
        run: cargo xtask test
      - uses: actions/upload-artifact@v4
        with:
          name: fmu-${{ matrix.platform }}
          path: target/fmu/AgriVehicle11Dof.fmu

  merge:
    needs: build
    runs-on: ubuntu-22.04
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@1.89
      - uses: actions/download-artifact@v4
        with:
          path: artifacts
      - name: Merge the platforms into one FMU
        run: |
          mkdir -p target/fmu
          cp artifacts/fmu-linux64/AgriVehicle11Dof.fmu target/fmu/AgriVehicle11Dof.fmu
          cargo xtask merge target/fmu/AgriVehicle11Dof.fmu \
            artifacts/fmu-win64/AgriVehicle11Dof.fmu artifacts/fmu-darwin64/AgriVehicle11Dof.fmu
      - uses: actions/upload-artifact@v4
        with:
          name: AgriVehicle11Dof
          path: target/fmu/AgriVehicle11Dof.fmu
