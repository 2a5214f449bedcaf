"""The identification pipeline end to end: experiment log -> data sets -> fitted model -> checks.

Pure apart from the vessels it is handed (the CLI does the files).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from companion.config import param, to_mapping
from companion.identification.experiment import ExperimentConfig, ExperimentLog, Step, Vessel, run_experiment
from companion.identification.extraction import (
    DataSet,
    Extraction,
    ExtractionConfig,
    damping_set,
    extract,
    inertia_set,
)
from companion.identification.fitting import (
    FittingConfig,
    TermFit,
    fit_damping,
    fit_inertia,
    fit_linear_terms,
)
from companion.identification.validation import (
    Run,
    ValidationConfig,
    ValidationResult,
    holdout_split,
    segment_runs,
    validate,
    validate_segments,
)
from companion.model.steady_state import envelope_from_points, r_envelope_of_u, solve_steady_state
from companion.model.vessel_model import ActuatorLimits, ValidDomain, VesselModel, VesselModelParams


@dataclass(frozen=True)
class SitlRunConfig:
    """The bundled SITL boat as the vessel: seeds and BoatConfig overrides (keys of sitl.boat.BoatConfig)."""

    seed: int = param(1, doc="rng seed of the identification boat")
    validation_seed: int = param(2, doc="rng seed of the validation boat")
    boat: dict[str, Any] = param(default_factory=dict, doc="BoatConfig overrides for the experiment")
    validation_boat: dict[str, Any] = param(default_factory=dict, doc="BoatConfig overrides for the validation "
                                                                      "run (the sea state)")


@dataclass(frozen=True)
class CharacterisationConfig:
    """Grid of inputs at which the plant's steady (U, r) is compared with the model's (sigma(x) = tau)."""

    throttles: tuple[float, ...] = param((0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0), min=0.0, max=1.0)
    rudders: tuple[float, ...] = param((0.0, 0.25, 0.5, 0.75, 1.0), min=-1.0, max=1.0)
    tol_u_mps: float = param(0.3, min=0.0, doc="stated tolerance on steady U")
    tol_u_rel: float = param(0.03, min=0.0, doc="plus this fraction of U")
    tol_r_rps: float = param(0.01, min=0.0, doc="stated tolerance on steady r")


@dataclass(frozen=True)
class IdentificationConfig:
    """config/identification.yaml."""

    name: str = param("sitl-boat", doc="vessel name written to the vessel file")
    experiment: ExperimentConfig = param(default_factory=ExperimentConfig)
    extraction: ExtractionConfig = param(default_factory=ExtractionConfig)
    fitting: FittingConfig = param(default_factory=FittingConfig)
    validation: ValidationConfig = param(default_factory=ValidationConfig)
    characterisation: CharacterisationConfig = param(default_factory=CharacterisationConfig)
    sitl: SitlRunConfig = param(default_factory=SitlRunConfig)
    actuators: ActuatorLimits = param(default_factory=ActuatorLimits)


@dataclass
class Identified:
    """Everything the fit produced."""

    model: VesselModel
    linear: VesselModel
    extraction: Extraction
    d_sigma: DataSet
    d_mu: DataSet
    d_mr: DataSet
    fits: dict[str, TermFit]
    steady_x: np.ndarray  # all accepted steady states (mirrored), before the throttle cut
    checks: dict[str, Any] = field(default_factory=dict)


def fit_model(log: ExperimentLog, cfg: IdentificationConfig, source: dict[str, str] | None = None) -> Identified:
    """Sec. 3.3-3.4: extraction, preprocessing, Algorithms 1-4, valid domain and V_s."""
    crit = cfg.experiment.criteria
    ex = extract(log, crit, cfg.extraction)
    d_sigma = damping_set(ex.steady, crit, cfg.extraction)
    d_mu = inertia_set(ex.inertia, "U", cfg.extraction)
    d_mr = inertia_set(ex.inertia, "r", cfg.extraction)
    sig_u, sig_r = fit_damping(d_sigma, cfg.fitting)
    m_u = fit_inertia(d_mu, cfg.fitting)
    m_r = fit_inertia(d_mr, cfg.fitting)
    xs = d_sigma.x
    env = envelope_from_points(xs)
    domain = ValidDomain(u_min_mps=float(max(crit.min_speed_mps, xs[:, 0].min())), u_max_mps=float(xs[:, 0].max()),
                         r_max_rps=float(np.abs(xs[:, 1]).max()), r_envelope_poly=r_envelope_of_u(xs),
                         u_min_of_r_poly=env.u_min_poly, u_max_of_r_poly=env.u_max_poly)
    src = {"method": "companion identify (Paper B Sec. 3, Appendix A)"} | (source or {})
    params = VesselModelParams(cfg.name, sig_u.term, sig_r.term, m_u.term, m_r.term, domain, cfg.actuators,
                               source=src)
    lin = fit_linear_terms(d_sigma, d_mu, d_mr)
    linear = VesselModel(VesselModelParams(cfg.name + "-linear-first-order", *lin, domain, cfg.actuators))
    all_x = np.array([p.x for p in ex.steady])
    all_x = np.concatenate([all_x, all_x * [1.0, -1.0]])
    return Identified(VesselModel(params), linear, ex, d_sigma, d_mu, d_mr,
                      {"sigma_u": sig_u, "sigma_r": sig_r, "m_u": m_u, "m_r": m_r}, all_x)


def run_and_fit(vessel: Vessel, cfg: IdentificationConfig, schedule: tuple[Step, ...] | None = None,
                source: dict[str, str] | None = None) -> tuple[ExperimentLog, Identified]:
    log = run_experiment(vessel, cfg.experiment, schedule)
    if log.aborted:
        raise RuntimeError(f"experiment aborted: {log.aborted}")
    return log, fit_model(log, cfg, source)


@dataclass(frozen=True)
class Characterisation:
    """Steady (U, r) of the plant and of the model at a grid of inputs."""

    tau: np.ndarray  # (N, 2)
    plant_x: np.ndarray  # (N, 2)
    model_x: np.ndarray  # (N, 2), nan where the model has no steady state in its domain
    within: np.ndarray  # (N,) bool: inside the stated tolerance
    in_domain: np.ndarray  # (N,) bool: plant steady state inside the model's domain box


def compare_characterisation(model: VesselModel, tau: np.ndarray, plant_x: np.ndarray,
                             cfg: CharacterisationConfig) -> Characterisation:
    """The model's steady states sigma(x) = tau (solved from the plant's) against the plant's.

    A model solution counts if the root finder converged, also just outside the domain
    box (full-rudder points sit on its r boundary, which is fitted to the same data)."""
    sol = solve_steady_state(model, tau, x_guess=plant_x)
    good = sol.converged
    mx = np.where(good[:, None], sol.x, np.nan)
    err = np.abs(mx - plant_x)
    within = (err[:, 0] <= cfg.tol_u_mps + cfg.tol_u_rel * plant_x[:, 0]) & (err[:, 1] <= cfg.tol_r_rps)
    in_dom = np.all(np.isclose(model.clamp_to_domain(plant_x), plant_x), axis=-1)
    return Characterisation(tau, plant_x, mx, within & good, in_dom)


def validation_summary(model_res: ValidationResult, linear_res: ValidationResult) -> dict[str, float]:
    """NRMS of both models against the measurement (and the noise-free state when known); ratios linear/model."""
    out = {"nrms_u": model_res.nrms_u, "nrms_r": model_res.nrms_r,
           "linear_nrms_u": linear_res.nrms_u, "linear_nrms_r": linear_res.nrms_r,
           "improvement_u": linear_res.nrms_u / model_res.nrms_u, "improvement_r": linear_res.nrms_r / model_res.nrms_r}
    out |= {"settled_nrms_u": model_res.nrms_u_settled, "settled_nrms_r": model_res.nrms_r_settled,
            "settled_linear_nrms_u": linear_res.nrms_u_settled, "settled_linear_nrms_r": linear_res.nrms_r_settled}
    if model_res.nrms_u_truth is not None and linear_res.nrms_u_truth is not None:
        out |= {"truth_nrms_u": model_res.nrms_u_truth, "truth_nrms_r": model_res.nrms_r_truth,
                "truth_linear_nrms_u": linear_res.nrms_u_truth, "truth_linear_nrms_r": linear_res.nrms_r_truth}
    return out


def holdout_validation(log: ExperimentLog, cfg: IdentificationConfig) -> dict[str, Any]:
    """Validation on the recorded boat itself: fit (model and linear baseline) without every
    ``holdout_every``-th step of each staircase, simulate both on those held-out steps. The model written is
    the fit on all steps; this estimates how it does on steps it has not seen. ValueError if the reduced log
    cannot be fitted or nothing is held out."""
    every = cfg.validation.holdout_every
    fit_log, held = holdout_split(log, every)
    runs = segment_runs(log, held)
    part = fit_model(fit_log, cfg)
    m = validate_segments(part.model, runs, cfg.validation.substeps)
    lin = validate_segments(part.linear, runs, cfg.validation.substeps)
    return {"method": f"every {every}th step of each staircase held out of the fit", "held_out_segments": m.segments,
            "held_out_samples": m.samples, "fit_segments": len(fit_log.segments),
            "nrms_u": m.nrms_u, "nrms_r": m.nrms_r, "linear_nrms_u": lin.nrms_u, "linear_nrms_r": lin.nrms_r,
            "held_out": [r.index for r in held]}


def validate_both(ident: Identified, run: Run, cfg: ValidationConfig) -> tuple[ValidationResult, ValidationResult]:
    return validate(ident.model, run, cfg.substeps), validate(ident.linear, run, cfg.substeps)


def vessel_document(ident: Identified, cfg: IdentificationConfig, log: ExperimentLog,
                    extra: dict[str, Any]) -> dict[str, Any]:
    """The vessel YAML: section 'vessel' (what load_vessel_model reads) and 'identification' (provenance)."""
    ex = ident.extraction
    fits = {}
    for k, f in ident.fits.items():
        fits[k] = {"lambda": f.cv.best_lambda, "cv_loss": min(f.cv.loss), "cv_groups": f.cv.n_groups,
                   "train_rms": f.train_rms, "n": f.n, "nonzero": int(np.count_nonzero(f.term.beta))}
        if f.hyper is not None:
            fits[k] |= {"tanh_a": f.hyper.a, "tanh_b": f.hyper.b}
    segs = log.segments
    return {
        "vessel": to_mapping(ident.model.params),
        "identification": {
            "experiment": to_mapping(cfg.experiment) | {
                "duration_s": float(log.time_s[-1] - log.time_s[0]) if log.time_s else 0.0,
                "segments": len(segs), "repositions": sum(s.kind == "resettle" for s in segs)},
            "extraction": ex.summary() | {"throttle_cut": cfg.extraction.throttle_cut},
            "rejections": [f"segment {r.segment}: {r.reason}: {r.detail}" for r in ex.rejections],
            "fit": fits,
        } | extra,
    }
