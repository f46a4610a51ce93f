"""`agrivib serve` as a child process for the HTTP tests (see the `agrivib_server` fixture).

The server is started on an ephemeral port (`--addr 127.0.0.1:0`); it prints
`listening on http://ADDR` on stdout once it listens, which is read with a timeout. Its stdout
is drained by a thread for as long as it runs (so that a full pipe never blocks it) and its
stderr goes to a file, quoted in every failure.
"""

from __future__ import annotations

import os
import queue
import re
import subprocess
import threading
from pathlib import Path

# The first line comes within milliseconds on a warm machine; a loaded 2-core CI box is slower.
START_TIMEOUT_S = 30.0
STOP_TIMEOUT_S = 10.0
LISTENING = re.compile(r"^listening on (http://\S+)\s*$")


def agrivib_binary(root: Path) -> Path:
    env = os.environ.get("AGRIVIB_BIN")
    return Path(env).resolve() if env else root / "target" / "release" / "agrivib"


class ServerError(RuntimeError):
    pass


class AgrivibServer:
    """A running `agrivib serve`; `base_url` is `http://127.0.0.1:PORT` (no trailing slash)."""

    def __init__(self, binary: Path, data_dir: Path, workers: int = 2):
        self.binary = binary
        self.data_dir = data_dir
        self.command = [str(binary), "serve", "--addr", "127.0.0.1:0", "--data-dir",
                        str(data_dir), "--workers", str(workers)]
        self.stderr_path = data_dir.parent / f"{data_dir.name}.stderr"
        self.stdout_lines: list[str] = []
        self.base_url = ""
        self._process: subprocess.Popen | None = None

    def stderr(self) -> str:
        try:
            return self.stderr_path.read_text(errors="replace").strip()
        except OSError:
            return ""

    def start(self) -> "AgrivibServer":
        self.data_dir.mkdir(parents=True, exist_ok=True)
        stderr = open(self.stderr_path, "wb")
        try:
            self._process = subprocess.Popen(
                self.command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=stderr,
                text=True, bufsize=1,
            )
        finally:
            stderr.close()
        lines: queue.Queue[str | None] = queue.Queue()

        def drain(stream) -> None:
            for line in stream:
                self.stdout_lines.append(line)
                lines.put(line)
            lines.put(None)

        threading.Thread(target=drain, args=(self._process.stdout,), daemon=True).start()
        try:
            line = lines.get(timeout=START_TIMEOUT_S)
        except queue.Empty:
            self.stop()
            raise ServerError(f"`{' '.join(self.command)}` printed nothing within "
                              f"{START_TIMEOUT_S} s; stderr: {self.stderr()!r}") from None
        if line is None:
            code = self._process.wait(timeout=STOP_TIMEOUT_S)
            raise ServerError(f"`{' '.join(self.command)}` exited {code} before listening; "
                              f"stderr: {self.stderr()!r}")
        match = LISTENING.match(line)
        if not match:
            self.stop()
            raise ServerError(f"`{' '.join(self.command)}` printed {line!r}, not "
                              f"`listening on http://ADDR`; stderr: {self.stderr()!r}")
        self.base_url = match.group(1).rstrip("/")
        return self

    def alive(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def stop(self) -> int | None:
        """Ends the server (SIGTERM, then SIGKILL) and returns its exit code."""
        process, self._process = self._process, None
        if process is None:
            return None
        if process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=STOP_TIMEOUT_S)
        return process.returncode
