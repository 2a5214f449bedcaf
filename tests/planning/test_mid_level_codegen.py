"""The compiled mid-level NLP (generated C, system cc, on-disk cache) solves the same problem as the
interpreted one, is reused from the cache, and falls back to the interpreted NLP without a compiler."""

from __future__ import annotations

import dataclasses
import logging
import math
import shutil

import numpy as np
import pytest

from companion.model.steady_state import envelope_of
from companion.model.vessel_model import load_vessel_model
from companion.planning.mid_level import load_mid_level_config
from companion.planning.mid_level.codegen import cache_dir
from companion.planning.mid_level.nlp import MidLevelNlp, NlpInput
from tests.planning.mid_level_inputs import head_on_input

# a short horizon keeps the C small (a few seconds to compile at -O0); the structure is the full one
_BASE = load_mid_level_config()
CFG = dataclasses.replace(_BASE, n_steps=6, max_moving=1, slot_buckets=(1,), max_static=1, static_buckets=(1,),
                          solver=dataclasses.replace(_BASE.solver, timeout_s=600.0, codegen_flags="-O0"))


@pytest.fixture(scope="module")
def envelope():
    return envelope_of(load_vessel_model("config/vessels/sitl_boat.yaml"))


def _head_on_input(nlp: MidLevelNlp) -> tuple[NlpInput, np.ndarray]:
    return head_on_input(nlp, CFG.n_steps)


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_compiled_and_interpreted_nlp_give_the_same_plan(envelope, tmp_path):
    cg = dataclasses.replace(CFG, solver=dataclasses.replace(CFG.solver, codegen=True, codegen_dir=str(tmp_path)))
    plain = MidLevelNlp(CFG, envelope)
    compiled = MidLevelNlp(cg, envelope)
    assert compiled.codegen_note.startswith("built ") and len(list(tmp_path.glob("*.so"))) == 1
    inp, x0 = _head_on_input(plain)
    for k_xi in (1.0, math.inf):  # a homotopy step with slack and the last one without
        a, b = plain.solve(inp, k_xi, x0), compiled.solve(inp, k_xi, x0)
        assert a.success and b.success and a.iterations == b.iterations
        pa, pb = plain.split(a.x)["eta"], compiled.split(b.x)["eta"]
        assert np.max(np.abs(pa - pb)) < 1e-6 and abs(a.cost - b.cost) < 1e-9
    # the plan leaves the line to starboard (east) for the head-on vessel: the compiled problem has its terms
    assert pb[1, -1] > 10.0
    again = MidLevelNlp(cg, envelope)  # same structure: loaded from the cache, not compiled again
    assert again.codegen_note.startswith("cached ") and len(list(tmp_path.glob("*.so"))) == 1
    changed = MidLevelNlp(dataclasses.replace(cg, k_ho=20.0), envelope)  # another constant: another library
    assert changed.codegen_note.startswith("built ") and len(list(tmp_path.glob("*.so"))) == 2


def test_no_compiler_falls_back_to_the_interpreted_nlp(envelope, tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    cg = dataclasses.replace(CFG, solver=dataclasses.replace(CFG.solver, codegen=True, codegen_dir=str(tmp_path)))
    with caplog.at_level(logging.WARNING):
        nlp = MidLevelNlp(cg, envelope)
    assert "no C compiler" in nlp.codegen_note and "using the interpreted NLP" in caplog.text
    inp, x0 = _head_on_input(nlp)
    assert nlp.solve(inp, math.inf, x0).success  # it still plans
    assert not list(tmp_path.glob("*.so"))


def test_cache_dir_follows_the_config_then_xdg(monkeypatch, tmp_path):
    assert cache_dir(str(tmp_path / "x")) == tmp_path / "x"
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir("") == tmp_path / "companion" / "mid_level"
