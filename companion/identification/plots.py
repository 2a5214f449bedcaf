"""Figures like Paper B Figs. 5-11: damping surface with measurements, inertia, step fit,
steady-state velocity envelope, validation. matplotlib with the Agg backend (files only)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from companion.identification.extraction import DataSet  # noqa: E402
from companion.identification.validation import Run, ValidationResult  # noqa: E402
from companion.model.steady_state import SteadyStateEnvelope  # noqa: E402
from companion.model.vessel_model import VesselModel  # noqa: E402


def _grid(model: VesselModel, n: int = 40):
    d = model.params.domain
    u, r = np.meshgrid(np.linspace(d.u_min_mps, d.u_max_mps, n), np.linspace(-d.r_max_rps, d.r_max_rps, n))
    return u, r, np.stack([u, r], axis=-1)


def plot_damping(model: VesselModel, ds: DataSet, path: Path) -> Path:
    """Paper B Figs. 5 and 8: sigma_U, sigma_r surfaces with the (mirrored) steady-state measurements."""
    u, r, x = _grid(model)
    s = model.damping(x)
    fig = plt.figure(figsize=(12, 5))
    for k, label in enumerate((r"$\sigma_U$ ($\tau_m$)", r"$\sigma_r$ ($\tau_\delta$)")):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.plot_surface(u, r, s[..., k], cmap="viridis", alpha=0.6, linewidth=0)
        colours = np.where(ds.weight >= 1.0, "red", np.where(ds.weight >= 0.5, "blue", "green"))
        ax.scatter(ds.x[:, 0], ds.x[:, 1], ds.y[:, k], c=colours, s=8)
        ax.set_xlabel("U [m/s]")
        ax.set_ylabel("r [rad/s]")
        ax.set_zlabel(label)
    fig.suptitle("Damping term (red W=1: full-turn average, blue W=0.5: straight)")
    return _save(fig, path)


def plot_inertia(model: VesselModel, d_mu: DataSet, d_mr: DataSet, path: Path) -> Path:
    """Paper B Figs. 7 and 9: m_U, m_r surfaces with the step measurements."""
    u, r, x = _grid(model)
    m = model.inertia(x)
    fig = plt.figure(figsize=(12, 5))
    for k, (label, ds) in enumerate(((r"$m_U$ [s$^2$/m]", d_mu), (r"$m_r$ [s$^2$]", d_mr))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.plot_surface(u, r, m[..., k], cmap="viridis", alpha=0.6, linewidth=0)
        ax.scatter(ds.x[:, 0], ds.x[:, 1], ds.y, c="red", s=8)
        ax.set_xlabel("U [m/s]")
        ax.set_ylabel("r [rad/s]")
        ax.set_zlabel(label)
    fig.suptitle("Inertia term with the eq. 6 step measurements")
    return _save(fig, path)


def plot_envelope(model: VesselModel, steady_x: np.ndarray, env: SteadyStateEnvelope, path: Path,
                  plant_x: np.ndarray | None = None, model_x: np.ndarray | None = None) -> Path:
    """Paper B Fig. 11 / Paper C eq. 3: identified steady states, r_env(U), V_s, and the plant's table."""
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.scatter(steady_x[:, 0], steady_x[:, 1], s=8, c="tab:blue", label="identified steady states")
    d = model.params.domain
    if d.r_envelope_poly:
        uu = np.linspace(d.u_min_mps, d.u_max_mps, 200)
        re = np.polyval(d.r_envelope_poly, uu)
        ax.plot(uu, re, "r-", label=r"$r_{env}(U)$ (4th order LS)")
        ax.plot(uu, -re, "r-")
    rr = np.linspace(env.r_min_rps, env.r_max_rps, 200)
    ax.plot(env.u_min(rr), rr, "k--", label=r"$V_s$: $U_{min}(r)$, $U_{max}(r)$")
    ax.plot(env.u_max(rr), rr, "k--")
    if plant_x is not None:
        ax.scatter(plant_x[:, 0], plant_x[:, 1], marker="x", c="tab:green", label="SITL characterisation")
        ax.scatter(plant_x[:, 0], -plant_x[:, 1], marker="x", c="tab:green")
    if model_x is not None:
        ax.scatter(model_x[:, 0], model_x[:, 1], marker="+", s=60, c="tab:orange", label=r"model $\sigma(x)=\tau$")
    ax.set_xlabel("U [m/s]")
    ax.set_ylabel("r [rad/s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("Steady-state velocities")
    return _save(fig, path)


def plot_validation(run: Run, model_res: ValidationResult, linear_res: ValidationResult, path: Path) -> Path:
    """Paper B Fig. 10: measured vs simulated U and r on the held-out run, with the inputs."""
    fig, axs = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    t = run.time_s
    for k, (label, unit) in enumerate((("U", "m/s"), ("r", "rad/s"))):
        axs[k].plot(t, run.x[:, k], "k-", lw=0.8, label="SITL (measured)")
        nr_m = model_res.nrms_u if k == 0 else model_res.nrms_r
        nr_l = linear_res.nrms_u if k == 0 else linear_res.nrms_r
        axs[k].plot(t, model_res.x_sim[:, k], "tab:red", lw=1.0, label=f"identified model (NRMS {nr_m:.3f})")
        axs[k].plot(t, linear_res.x_sim[:, k], "tab:blue", lw=1.0, ls="--",
                    label=f"linear first-order (NRMS {nr_l:.3f})")
        axs[k].set_ylabel(f"{label} [{unit}]")
        axs[k].legend(fontsize=8, loc="upper right")
        axs[k].grid(alpha=0.3)
    axs[2].plot(t, run.tau[:, 0], label=r"$\tau_m$")
    axs[2].plot(t, run.tau[:, 1], label=r"$\tau_\delta$")
    axs[2].set_ylabel("input")
    axs[2].set_xlabel("t [s]")
    axs[2].legend(fontsize=8)
    axs[2].grid(alpha=0.3)
    fig.suptitle("Validation on a held-out input sequence")
    return _save(fig, path)


def plot_step_fit(t_s: np.ndarray, dy: np.ndarray, point, path: Path, unit: str) -> Path:
    """Paper B Fig. 6: one step response and eq. 6 simulated with the fitted inertia and with m/2, 2m."""
    fig, ax = plt.subplots(figsize=(7, 4))
    tt = t_s - point.t_start_s
    ax.plot(tt, dy, "k-", lw=1, label="measured")
    y_ss = point.dtau / point.k
    for f, style in ((0.5, ":"), (1.0, "-"), (2.0, "--")):
        m = point.inertia * f
        ax.plot(tt, y_ss * (1 - np.exp(-point.k * tt / m)), style, label=f"eq. 6, m = {m:.4g}")
    ax.set_xlabel("t after the step [s]")
    ax.set_ylabel(f"d{point.channel} [{unit}]")
    ax.set_title(f"Inertia extraction, {point.channel} step at x = ({point.x[0]:.1f} m/s, {point.x[1]:.3f} rad/s)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_cv(fits: dict, path: Path) -> Path:
    """Algorithm 1: leave-one-group-out CV loss over lambda per term."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, f in fits.items():
        loss = np.array(f.cv.loss)
        ax.loglog(f.cv.lambdas, loss / loss.min(), label=f"{name} (lambda={f.cv.best_lambda:.1e})")
    ax.set_xlabel(r"$\lambda$")
    ax.set_ylabel("CV loss / min")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
