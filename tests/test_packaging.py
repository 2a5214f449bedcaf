"""A wheel installed in a fresh venv outside the checkout starts: sitl, run and scenario run on the shipped defaults.

Offline: the wheel is built without build isolation (setuptools and wheel of the test venv) and installed
with --no-index --no-deps into a venv that reuses the already-installed dependencies through a .pth line
(not their .pth files, so the editable install of the checkout is not visible there).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import threading
import time
from pathlib import Path

import pytest

from sitl.mavlink_endpoints import free_local_port, stop_process

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "build", "out")
    for name in ("companion", "sitl", "config", "systemd"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    for name in ("setup.py", "pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    dist = base / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "--no-index",
                    "-w", str(dist), str(src)], check=True, timeout=300, cwd=base)
    wheel = next(dist.glob("asv_companion-*.whl"))
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             capture_output=True, text=True, check=True).stdout.strip()
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    Path(purelib, "_reuse_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-index", "--no-deps",
                    str(wheel)], check=True, timeout=300)
    shutil.rmtree(src)  # nothing of the checkout is left to fall back on
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "COMPANION_CONFIG", "VIRTUAL_ENV")}
    env["COMPANION_CONFIG"] = ""  # shipped defaults only (never the machine's /etc/companion/)
    run_dir = base / "cwd"
    run_dir.mkdir()
    return {"bin": venv / "bin", "env": env, "cwd": run_dir, "purelib": Path(purelib), "base": base}


def _cmd(inst, *args, timeout=120, env=None):
    return subprocess.run([str(inst["bin"] / "companion"), *args], capture_output=True, text=True,
                          timeout=timeout, cwd=inst["cwd"], env=env or inst["env"])


def test_installed_package_reads_its_config_from_package_data(installed):
    p = _cmd(installed, "check-config")
    assert p.returncode == 0, p.stderr
    defaults = installed["purelib"] / "companion" / "_defaults"
    assert f"# shipped defaults: {defaults}" in p.stdout
    assert (defaults / "vessels" / "sitl_boat.yaml").is_file() and (defaults / "scenarios" / "demo.yaml").is_file()
    assert "control.vessel_file" in p.stdout and "# configuration OK" in p.stdout
    # every file under config/ ships (globs, so new tuning files and charts are picked up)
    shipped = {f.relative_to(ROOT / "config") for f in (ROOT / "config").rglob("*") if f.is_file()}
    assert shipped and all((defaults / f).is_file() for f in shipped)
    unit = _cmd(installed, "install-service", "--print")
    assert unit.returncode == 0 and f"ExecStart={installed['bin'] / 'companion'} -v run" in unit.stdout


def test_installed_sitl_and_run_talk_over_mavlink(installed):
    gcs, comp = free_local_port(), free_local_port()
    user = installed["base"] / "ports.yaml"
    user.write_text(f"sitl:\n  endpoints: {{gcs_tcp_port: {gcs}, companion_tcp_port: {comp}, udp_out_port: 0}}\n")
    env = dict(installed["env"], COMPANION_CONFIG=str(user))
    sim = subprocess.Popen([str(installed["bin"] / "companion"), "sitl", "--speedup", "2"], cwd=installed["cwd"],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = ""
        deadline = time.monotonic() + 60
        while f"tcp:127.0.0.1:{comp}" not in line and time.monotonic() < deadline:
            line = sim.stdout.readline()
            assert line or sim.poll() is None, sim.stderr.read()
        assert f"companion run --connect tcp:127.0.0.1:{comp}" in line
        run = subprocess.Popen([str(installed["bin"] / "companion"), "-v", "run", "--connect",
                                f"tcp:127.0.0.1:{comp}"], cwd=installed["cwd"], env=installed["env"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines: list[str] = []
        reader = threading.Thread(target=lambda: lines.extend(iter(run.stderr.readline, "")), daemon=True)
        reader.start()
        try:
            deadline = time.monotonic() + 120  # imports and a loaded CI machine: generous, ends at the event
            while not any("autopilot connected" in ln for ln in lines) and time.monotonic() < deadline:
                assert run.poll() is None, "".join(lines)
                time.sleep(0.2)
            time.sleep(2.0)  # parameters, mission download, a few controller ticks
            assert run.poll() is None, "".join(lines)
        finally:
            stop_process(run, 30.0)
            reader.join(timeout=10)
        err = "".join(lines)
        assert run.returncode == 0, err
        assert "autopilot connected" in err and "pipeline bcmpc" in err
        assert "companion stopped" in err and "Traceback" not in err
    finally:
        stop_process(sim, 20.0)


def test_installed_scenario_run_of_a_shipped_scenario(installed):
    out = installed["base"] / "scenario"
    p = _cmd(installed, "scenario", "run", "demo", "--duration", "40", "--no-plot", "--out", str(out), timeout=300)
    assert p.returncode == 0, p.stderr
    assert "demo [bcmpc, ais, seed 1]: collision=False" in p.stdout
    assert list(out.glob("demo-bcmpc-short-ais-s1.json"))
