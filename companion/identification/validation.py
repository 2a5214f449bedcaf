"""Model verification (Paper B Sec. 3.5): simulate an identified model on a held-out input sequence.

The model (4) is integrated (RK4, zero-order hold on the recorded inputs)
from the first measured state; the state is kept in the box of the model's
valid domain (a polynomial extrapolated outside its data is meaningless; the
paper notes the same deviation when leaving it, Fig. 10). The errors are
normalised RMS: RMS(sim - meas) divided by the range (max - min) of the
measured signal over the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from companion.config import param
from companion.identification.experiment import ExperimentLog, Sample, SegmentRecord, Vessel
from companion.model.vessel_model import VesselModel


@dataclass(frozen=True)
class ValidationConfig:
    """The held-out run: random piecewise-constant throttle/rudder, both rudder signs."""

    duration_s: float = param(1200.0, min=10.0)
    dwell_s: tuple[float, float] = param((15.0, 60.0), min=0.1, doc="range of the hold time of each input")
    throttle: tuple[float, float] = param((0.15, 0.6), min=0.0, max=1.0, doc="range of tau_m")
    rudder: tuple[float, float] = param((-1.0, 1.0), min=-1.0, max=1.0, doc="range of tau_delta")
    seed: int = param(7, doc="seed of the input sequence (not one used for identification)")
    substeps: int = param(2, min=1, doc="RK4 steps per sample when simulating the model")
    holdout_every: int = param(4, min=2, max=50, doc="validation on the recorded log (--from-log, --mavlink): "
                                                     "every k-th step of each staircase is held out of the fit")


@dataclass(frozen=True)
class Run:
    """A recorded open-loop run: times, inputs applied, and the measured U, r."""

    time_s: np.ndarray
    tau: np.ndarray  # (N, 2)
    x: np.ndarray  # (N, 2) measured [U, r]
    x_truth: np.ndarray | None = None  # (N, 2) noise-free [U, r] when the vessel is simulated


def input_sequence(cfg: ValidationConfig) -> list[tuple[float, float, float]]:
    """(t_start_s, tau_m, tau_delta) of the validation inputs, seeded."""
    rng = np.random.default_rng(cfg.seed)
    out, t = [], 0.0
    while t < cfg.duration_s:
        out.append((t, float(rng.uniform(*cfg.throttle)), float(np.round(rng.uniform(*cfg.rudder), 2))))
        t += float(rng.uniform(*cfg.dwell_s))
    return out


def record_run(vessel: Vessel, sequence: list[tuple[float, float, float]], duration_s: float) -> Run:
    """Apply ``sequence`` open loop on ``vessel`` for ``duration_s`` and record U, r."""
    ts, taus, xs, truth = [], [], [], []
    k = 0
    t0: float | None = None
    cmd = sequence[0][1:]
    vessel.command(*cmd)
    while True:
        s: Sample | None = vessel.next_sample()
        if s is None:
            continue
        t0 = s.time_s if t0 is None else t0
        t = s.time_s - t0
        if t >= duration_s:
            break
        ts.append(t)
        taus.append(cmd)
        xs.append((s.sog_mps, s.yaw_rate_rps))
        truth.append(getattr(vessel, "last_truth_x", None))
        while k + 1 < len(sequence) and t >= sequence[k + 1][0]:
            k += 1
            cmd = sequence[k][1:]
            vessel.command(*cmd)
    has_truth = bool(truth) and all(v is not None for v in truth)
    return Run(np.array(ts), np.array(taus), np.array(xs), np.array(truth) if has_truth else None)


def simulate(model: VesselModel, time_s: np.ndarray, tau: np.ndarray, x0, substeps: int = 2) -> np.ndarray:
    """Integrate eq. (4) over the recorded inputs (held per sample) from x0; returns (N, 2).

    RK4 on the model's CasADi twin, rolled over the whole run with ``mapaccum``
    (one call instead of a Python loop); the state is clipped to the domain box.
    """
    d = model.params.domain
    lo, hi = ca.DM([d.u_min_mps, -d.r_max_rps]), ca.DM([d.u_max_mps, d.r_max_rps])
    acc = model.casadi_functions()["acceleration"]
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("tau", 2)
    h = ca.SX.sym("h")
    xi = x
    for _ in range(substeps):
        k1 = acc(xi, u)
        k2 = acc(xi + h / 2 * k1, u)
        k3 = acc(xi + h / 2 * k2, u)
        k4 = acc(xi + h * k3, u)
        xi = ca.fmin(ca.fmax(xi + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), lo), hi)
    step = ca.Function("rk4_step", [x, u, h], [xi])
    time_s = np.asarray(time_s, dtype=float)
    tau = np.asarray(tau, dtype=float)
    x_start = model.clamp_to_domain(np.asarray(x0, dtype=float))
    if len(time_s) < 2:
        return x_start[None, :]
    roll = step.mapaccum(len(time_s) - 1)
    traj = np.array(roll(x_start, tau[:-1].T, np.diff(time_s)[None, :] / substeps)).T
    return np.vstack([x_start, traj])


def nrms(sim: np.ndarray, meas: np.ndarray) -> float:
    """RMS error normalised by the range of the measurement."""
    span = float(np.max(meas) - np.min(meas))
    if span <= 0:
        raise ValueError("measured signal is constant; normalised RMS undefined")
    return float(np.sqrt(np.mean((sim - meas) ** 2)) / span)


@dataclass(frozen=True)
class ValidationResult:
    """Normalised RMS errors of U and r of a model on a run, and its simulated response."""

    nrms_u: float
    nrms_r: float
    x_sim: np.ndarray
    nrms_u_truth: float | None = None  # against the noise-free plant state, when known
    nrms_r_truth: float | None = None
    nrms_u_settled: float | None = None  # only samples >= settle_s after the last input change
    nrms_r_settled: float | None = None


def settled_mask(run: Run, settle_s: float) -> np.ndarray:
    """Samples at least ``settle_s`` after the last change of either input."""
    change = np.r_[True, np.any(np.diff(run.tau, axis=0) != 0, axis=1)]
    last = np.maximum.accumulate(np.where(change, run.time_s, -np.inf))
    return run.time_s - last >= settle_s


def validate(model: VesselModel, run: Run, substeps: int = 2, settle_s: float = 15.0) -> ValidationResult:
    """NRMS of the simulated model against the run: all samples, noise-free truth (if known), settled parts.

    The settled errors use the same normalisation (range over the whole run)."""
    x_sim = simulate(model, run.time_s, run.tau, run.x[0], substeps)
    tu = tr = None
    if run.x_truth is not None:
        tu, tr = nrms(x_sim[:, 0], run.x_truth[:, 0]), nrms(x_sim[:, 1], run.x_truth[:, 1])
    m = settled_mask(run, settle_s)
    span = np.ptp(run.x, axis=0)
    su, sr = (float(np.sqrt(np.mean((x_sim[m, k] - run.x[m, k]) ** 2)) / span[k]) for k in (0, 1))
    return ValidationResult(nrms(x_sim[:, 0], run.x[:, 0]), nrms(x_sim[:, 1], run.x[:, 1]), x_sim, tu, tr, su, sr)


# -- held out of the recorded log itself (the boat that was recorded, not a simulator) ---------------------

_MIN_HOLDOUT_SAMPLES = 10


def holdout_split(log: ExperimentLog, every: int) -> tuple[ExperimentLog, list[SegmentRecord]]:
    """(the log to fit: without the held-out steps' records, the held-out records). Within each staircase the
    steps at positions every//2, every//2 + every, ... are held out: spread over the staircase (low and high
    inputs), the same share of every staircase. The time series stays whole (the extraction reads segments
    by their records; a step right after a held-out one then has no clean start and gives no inertia)."""
    by_stair: dict[int, list[SegmentRecord]] = {}
    for rec in log.segments:
        if rec.kind in ("throttle", "rudder"):
            by_stair.setdefault(rec.staircase, []).append(rec)
    held: set[int] = set()
    for recs in by_stair.values():
        steps = sorted({r.step_index for r in recs})
        out = set(steps[every // 2::every])
        held |= {r.index for r in recs if r.step_index in out}
    fit = ExperimentLog(**{k: getattr(log, k) for k in ("time_s", "north_m", "east_m", "sog_mps", "heading_rad",
                                                        "yaw_rate_rps", "throttle", "rudder", "segment")},
                        segments=[r for r in log.segments if r.index not in held], aborted=log.aborted)
    return fit, [r for r in log.segments if r.index in held]


def segment_runs(log: ExperimentLog, records: list[SegmentRecord]) -> list[Run]:
    """Each record's recorded samples as a Run (the step's transient from the previous input included)."""
    a = log.arrays()
    runs = []
    for rec in records:
        sel = a["segment"] == rec.index
        if sel.sum() >= _MIN_HOLDOUT_SAMPLES:
            runs.append(Run(a["time_s"][sel], np.stack([a["throttle"][sel], a["rudder"][sel]], axis=1),
                            np.stack([a["sog_mps"][sel], a["yaw_rate_rps"][sel]], axis=1)))
    return runs


@dataclass(frozen=True)
class HoldoutResult:
    """NRMS of a model over held-out segments: each simulated from its own first measured state, the errors
    of all samples pooled and normalised by the range of the measured signal over all of them."""

    nrms_u: float
    nrms_r: float
    segments: int
    samples: int


def validate_segments(model: VesselModel, runs: list[Run], substeps: int = 2) -> HoldoutResult:
    """Paper B Sec. 3.5's check on held-out segments of the recorded log (open loop, recorded inputs)."""
    if not runs:
        raise ValueError("no held-out segment with enough samples")
    sims = [simulate(model, r.time_s, r.tau, r.x[0], substeps) for r in runs]
    meas = np.concatenate([r.x for r in runs])
    sim = np.concatenate(sims)
    return HoldoutResult(nrms(sim[:, 0], meas[:, 0]), nrms(sim[:, 1], meas[:, 1]), len(runs), len(meas))
