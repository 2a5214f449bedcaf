"""MAVProxy, the real ground station, driven through its stdin with its stdout read by a thread (tests)."""

from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")


class MavProxy:
    """MAVProxy driven through stdin, its stdout read by a thread."""

    def __init__(self, port: int, cwd: Path, modules: str = "wp", target_component: int = 1):
        exe = str(MAVPROXY) if MAVPROXY.exists() else shutil.which("mavproxy.py")
        env = dict(os.environ, HOME=str(cwd), PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(
            [sys.executable, exe, f"--master=tcp:127.0.0.1:{port}", "--target-system=1", f"--target-component={target_component}",
             "--no-state", f"--default-modules={modules}", "--streamrate=4"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=cwd, env=env)
        self.lines: queue.Queue[str] = queue.Queue()
        self.output: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def send(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float) -> str:
        deadline = time.monotonic() + timeout_s
        rx = re.compile(pattern)
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            self.output.append(line)
            if rx.search(line):
                return line
        raise AssertionError(f"MAVProxy never printed /{pattern}/; output:\n" + "\n".join(self.output[-40:]))

    def close(self, graceful: bool = True) -> None:
        """``exit`` (graceful: MAVProxy may take seconds to leave), else SIGTERM at once."""
        if self.proc.poll() is None:
            try:
                if not graceful:
                    raise OSError("not graceful")
                self.send("exit")
                self.proc.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.terminate()
                try:
                    self.proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait()
