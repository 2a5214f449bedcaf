"""Issue 15: the lock-step speed-ups change no result. A short run with the fast paths (the boat's written-out
RK4 loop, the controller's one-state model terms) and the same run on the reference forms agree bit for bit."""

import dataclasses

import numpy as np

from companion.control.core import ModelTerms
from companion.scenario.cli import scenario_path
from companion.scenario.fingerprint import differences, fingerprint
from companion.scenario.format import load_scenario
from companion.scenario.report import metrics
from companion.scenario.runner import run
from sitl.boat import Boat


def _fingerprint(sc) -> dict:
    log = run(sc, progress=False)
    return fingerprint(log, metrics(log))


def test_fast_paths_give_the_reference_run_bit_for_bit(monkeypatch):
    sc = dataclasses.replace(load_scenario(scenario_path("paper-f-sim1-ho-cs")), duration_s=40.0,
                             sea_state="slight")
    fast = _fingerprint(sc)

    def reference_substeps(self, n_steps, h):
        for _ in range(n_steps):
            self._substep(h)

    def reference_inertia(self, u, r):
        return tuple(self.model.inertia(np.array([min(max(u, self._u_lo), self._u_hi),
                                                  min(max(r, -self._r_max), self._r_max)])).tolist())

    def reference_damping(self, u, r):
        return tuple(self.model.damping(np.array([min(max(u, self._u_lo), self._u_hi),
                                                  min(max(r, -self._r_max), self._r_max)])).tolist())

    monkeypatch.setattr(Boat, "_substeps", reference_substeps)
    monkeypatch.setattr(ModelTerms, "inertia", reference_inertia)
    monkeypatch.setattr(ModelTerms, "damping", reference_damping)
    reference = _fingerprint(sc)
    assert differences(fast, reference) == []
    assert fast["metrics"]["plan_iterations"] >= 8  # the BC-MPC planned all along: a run, not a stub
