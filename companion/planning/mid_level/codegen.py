"""Compiled mid-level NLP: the C code of the fixed, parameterised problem generated once by casadi, built
with the system C compiler into a shared library cached on disk, and loaded back as the IPOPT solver.

The functions IPOPT calls (objective, constraints, their derivatives and the Lagrangian Hessian) are
generated with ``Function.generate_dependencies``; the cache key is the SHA-256 of that C text (it holds
the problem's structure and every constant baked into it), the compiler flags and the casadi version, so
a changed config or model gives a new library and an unchanged one is never rebuilt. The library is loaded
with ``nlpsol(name, "ipopt", path.so)``. When there is no compiler, or it fails or times out, the caller
keeps the interpreted problem and the log says so.

This module does file and process I/O at construction only; the solve path stays pure.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

log = logging.getLogger(__name__)


def cache_dir(configured: str = "") -> Path:
    """``configured`` if set, else ``$XDG_CACHE_HOME/companion/mid_level`` (default ``~/.cache``)."""
    if configured:
        return Path(configured).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "companion" / "mid_level"


@dataclass(frozen=True)
class CompiledNlp:
    """What :func:`compiled_solver` did: the solver (None: keep the interpreted one) and why."""

    solver: ca.Function | None
    note: str
    library: Path | None = None
    built: bool = False  # compiled now (False: loaded from the cache, or not compiled)


def compiled_solver(solver: ca.Function, opts: dict, directory: Path, cflags: str = "-O1",
                    timeout_s: float = 600.0) -> CompiledNlp:
    """The IPOPT solver ``solver`` (an interpreted nlpsol) rebuilt over its generated, compiled C code.

    ``opts`` are the nlpsol options of ``solver`` (``expand`` is dropped: the library is already code)."""
    name = solver.name()
    with tempfile.TemporaryDirectory(prefix="mid_level_cg_") as tmp:
        c_file = Path(tmp) / f"{name}.c"
        cwd = os.getcwd()
        try:
            os.chdir(tmp)  # generate_dependencies writes into the working directory
            solver.generate_dependencies(c_file.name)
        finally:
            os.chdir(cwd)
        text = c_file.read_bytes()
        key = hashlib.sha256(text + cflags.encode() + ca.__version__.encode()).hexdigest()[:20]
        library = directory / f"{name}_{key}.so"
        built = False
        if not library.exists():
            cc = shutil.which(os.environ.get("CC", "cc"))
            if cc is None:
                return CompiledNlp(None, f"no C compiler ({os.environ.get('CC', 'cc')}) found: "
                                         "using the interpreted NLP")
            directory.mkdir(parents=True, exist_ok=True)
            partial = directory / f".{library.name}.{os.getpid()}.tmp"
            cmd = [cc, *shlex.split(cflags), "-fPIC", "-shared", str(c_file), "-o", str(partial)]
            try:
                done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, check=False)
            except subprocess.TimeoutExpired:
                partial.unlink(missing_ok=True)
                return CompiledNlp(None, f"{cc} {cflags} over {timeout_s:.0f} s: using the interpreted NLP")
            if done.returncode != 0:
                partial.unlink(missing_ok=True)
                return CompiledNlp(None, f"{cc} {cflags} failed ({done.stderr.strip()[-300:]}): "
                                         "using the interpreted NLP")
            os.replace(partial, library)  # atomic: a concurrent builder never loads half a file
            built = True
    opts = {k: v for k, v in opts.items() if k != "expand"}
    return CompiledNlp(ca.nlpsol(name, "ipopt", str(library), opts),
                       f"{'built' if built else 'cached'} {library}", library, built)
