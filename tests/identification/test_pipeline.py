"""End to end: experiment -> extraction -> fit -> vessel file -> validation, on the synthetic vessel
and (reduced grid, lock-step) on the bundled SITL boat."""

import dataclasses

import numpy as np
import yaml

from companion.identification.experiment import ExperimentConfig, SitlVessel
from companion.identification.pipeline import (
    CharacterisationConfig,
    IdentificationConfig,
    compare_characterisation,
    run_and_fit,
    validate_both,
    vessel_document,
)
from companion.identification.validation import ValidationConfig, input_sequence, record_run
from companion.model import load_vessel_model
from companion.model.steady_state import envelope_of

from .synthetic import FirstOrderVessel

REDUCED = ExperimentConfig(throttle_step=0.2, rudder_step=0.25, throttle_staircase_rudders=(0.0, 0.5, 1.0),
                           rudder_staircase_throttles=(0.25, 0.6))


def _cfg(**kw):
    from companion.identification.extraction import ExtractionConfig

    return IdentificationConfig(name="test", experiment=REDUCED, extraction=ExtractionConfig(throttle_cut=1.0), **kw)


def test_synthetic_vessel_identified_and_written(tmp_path):
    cfg = _cfg()
    log, ident = run_and_fit(FirstOrderVessel(), cfg)
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(vessel_document(ident, cfg, log, {}), sort_keys=False))
    model = load_vessel_model(path)  # what the other layers load
    x = np.array([[8.0, 0.05], [12.0, -0.1]])
    np.testing.assert_allclose(model.damping(x), ident.model.damping(x))
    # known plant: U_ss = 16 tau_m, and m_U = T_U / K_U = 0.25
    np.testing.assert_allclose(model.damping(np.array([[8.0, 0.0]]))[0, 0], 0.5, atol=0.01)
    np.testing.assert_allclose(model.inertia(np.array([[8.0, 0.0]]))[0, 0], 0.25, rtol=0.1)  # lasso shrinks a little
    assert envelope_of(model).contains(np.array([8.0, 0.0]))
    doc = yaml.safe_load(path.read_text())["identification"]
    assert doc["experiment"]["throttle_step"] == 0.2 and doc["fit"]["sigma_u"]["cv_groups"] >= 3
    vcfg = ValidationConfig(duration_s=300.0, seed=11, throttle=(0.25, 0.6))  # inside the identified domain
    run = record_run(FirstOrderVessel(), input_sequence(vcfg), vcfg.duration_s)
    res, _ = validate_both(ident, run, vcfg)
    assert res.nrms_u < 0.05 and res.nrms_r < 0.02  # U: the start from rest lies below the domain


def test_sitl_boat_reduced_grid_matches_its_characterisation():
    """Lock-step on the real SITL physics (reduced grid): the model's steady states at inputs inside the
    grid match the SITL's own steady-state solver."""
    from sitl.boat import Boat, load_boat_config
    from sitl.characterize import steady_state

    boat_cfg = load_boat_config()
    cfg = _cfg()
    cfg = dataclasses.replace(cfg, experiment=dataclasses.replace(
        cfg.experiment, max_dwell_s=300.0, throttle_step=0.25, rudder_step=0.5, rudder_staircase_throttles=(0.6,)))
    vessel = SitlVessel(Boat(boat_cfg, rng=np.random.default_rng(1)), 0.1)
    log, ident = run_and_fit(vessel, cfg)
    assert ident.d_sigma.x[:, 0].max() > 15.0  # the staircases reached planing speed
    taus = np.array([(0.4, 0.0), (0.6, 0.5), (0.8, 0.0), (0.6, 0.25)])
    plant = np.array([(s.speed_mps, s.yaw_rate_rps) for s in (steady_state(boat_cfg, *t) for t in taus)])
    cc = CharacterisationConfig(tol_u_mps=0.5, tol_u_rel=0.03, tol_r_rps=0.02)
    char = compare_characterisation(ident.model, taus, plant, cc)
    assert char.within.all(), (char.model_x, char.plant_x)


def test_experiment_log_saved_and_refitted_identically(tmp_path):
    from companion.identification.cli import load_log, save_log
    from companion.identification.experiment import Step, run_experiment
    from companion.identification.extraction import extract

    log = run_experiment(FirstOrderVessel(), REDUCED, (Step(0, "throttle", 0.3, 0.5), Step(0, "throttle", 0.5, 0.5)))
    save_log(log, tmp_path / "log.npz")
    back = load_log(tmp_path / "log.npz")
    assert back.segments == log.segments and back.time_s == log.time_s
    a, b = extract(log, REDUCED.criteria, _cfg().extraction), extract(back, REDUCED.criteria, _cfg().extraction)
    assert a.steady == b.steady and a.inertia == b.inertia
