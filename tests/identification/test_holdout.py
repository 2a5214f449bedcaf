"""Validation on held-out steps of the recorded log itself (``companion identify --from-log``): the boat
that was recorded, not the bundled simulator."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
import pytest
import yaml

from companion.config import to_mapping
from companion.identification import cli
from companion.identification.experiment import run_experiment
from companion.identification.pipeline import fit_model
from companion.identification.validation import holdout_split, segment_runs, validate_segments
from companion.model.vessel_model import load_vessel_model

from .synthetic import FirstOrderVessel
from .test_pipeline import REDUCED, _cfg

#: two throttle staircases and one rudder staircase: enough steps to hold some out, a few seconds to run
SMALL = dataclasses.replace(REDUCED, throttle_step=0.25, throttle_staircase_rudders=(0.0, 1.0),
                            rudder_staircase_throttles=(0.6,))


def _log(**vessel):
    return run_experiment(FirstOrderVessel(**vessel), SMALL)


@pytest.fixture(scope="module")
def log():
    return _log()


def _small_cfg():
    """The small grid, and coarser lambda / (a, b) grids (the fit is the slow part)."""
    cfg = _cfg()
    fitting = dataclasses.replace(cfg.fitting, lambdas=(1e-7, 1e-1, 7), tanh_a=(0.5, 2.0, 5.0), tanh_b=(-1.0, 0.0, 1.0))
    return dataclasses.replace(cfg, experiment=SMALL, fitting=fitting)


def test_every_kth_step_of_each_staircase_is_held_out_of_the_fit(log):
    fit, held = holdout_split(log, 4)
    stairs = {r.staircase for r in log.segments if r.kind in ("throttle", "rudder")}
    assert {r.staircase for r in held} == stairs  # every staircase gives held-out steps
    held_idx = {r.index for r in held}
    assert held_idx and not held_idx & {r.index for r in fit.segments}
    assert len(fit.segments) + len(held) == len(log.segments)
    steps = sorted({r.step_index for r in log.segments if r.staircase == held[0].staircase
                    and r.kind in ("throttle", "rudder")})
    assert sorted({r.step_index for r in held if r.staircase == held[0].staircase}) == steps[2::4]


def test_held_out_error_is_small_for_the_recorded_boat_and_large_for_another(log):
    """The number measures the fit to the recorded boat: the model fitted without the held-out steps
    predicts them; the same steps of a boat with half the turn rate it does not."""
    cfg = _small_cfg()
    fit_log, held = holdout_split(log, cfg.validation.holdout_every)
    part = fit_model(fit_log, cfg)
    own = validate_segments(part.model, segment_runs(log, held))
    assert own.segments >= 4 and own.nrms_u < 0.05 and own.nrms_r < 0.05, own
    other = _log(k_r=0.1)
    _, other_held = holdout_split(other, cfg.validation.holdout_every)
    wrong = validate_segments(part.model, segment_runs(other, other_held))
    assert wrong.nrms_r > 3 * own.nrms_r, (wrong, own)


def test_from_log_reports_the_held_out_validation_not_a_simulator_run(log, tmp_path, capsys):
    conf = tmp_path / "ident.yaml"
    conf.write_text(yaml.safe_dump(to_mapping(_small_cfg())))
    cli.save_log(log, tmp_path / "log.npz")
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    args = parser.parse_args(["--from-log", str(tmp_path / "log.npz"), "--config", str(conf),
                              "--out", str(tmp_path / "v.yaml"), "--rudder-rate", "0.6667", "--throttle-rate", "1.6667"])
    assert cli.main(args) == 0
    # the boat's actuator rates (vessel data the operator gives) are what the vessel file carries
    act = load_vessel_model(tmp_path / "v.yaml").params.actuators
    assert (act.rudder_rate_per_s, act.throttle_rate_per_s) == (0.6667, 1.6667)
    out = capsys.readouterr().out
    assert "held-out validation on the recorded log" in out and "validation (slight sea" not in out
    doc = yaml.safe_load((tmp_path / "v.yaml").read_text())["identification"]
    hv = doc["holdout_validation"]
    assert hv["nrms_u"] < 0.05 and "validation" not in doc and "characterisation" not in doc
    assert np.isfinite(hv["linear_nrms_r"]) and hv["held_out_segments"] >= 4
