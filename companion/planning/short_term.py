"""Selection of the short-term layer (BC-MPC or DW) from config, behind one interface:
``layer.step(own_state, tracks, desired_trajectory, time_s) -> result`` with
``result.plan.reference(t) -> MotionReference``, ``result.all_in_collision`` and
``result.chosen_north_east``; ``layer.config.period_s`` is its iteration period."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from companion.config import CONFIG_DIR, load, param
from companion.model.vessel_model import VesselModel
from companion.planning.bcmpc import BcmpcConfig, BranchingCourseMpc
from companion.planning.dynamic_window import DwConfig, DynamicWindow
from companion.planning.occupancy import OccupancyGrid


@dataclass(frozen=True)
class ShortTermConfig:
    layer: str = param("bcmpc", choices=("bcmpc", "dw"), doc="the short-term COLAV layer")


def make_layer(model: VesselModel, layer: str | None = None, grid: OccupancyGrid | None = None,
               config_dir: Path = CONFIG_DIR, bcmpc_file: Path | None = None):
    """The configured short-term layer (``layer`` overrides config/bcmpc.yaml short_term.layer;
    ``bcmpc_file`` another file with a ``bcmpc`` section, e.g. for a tuning study).
    The DW has no static-obstacle term (Paper D), so a chart is used by the BC-MPC only."""
    name = layer or load(config_dir / "bcmpc.yaml", ShortTermConfig, section="short_term").layer
    if name == "bcmpc":
        return BranchingCourseMpc(load(bcmpc_file or config_dir / "bcmpc.yaml", BcmpcConfig, section="bcmpc"), model,
                                  grid)
    if name == "dw":
        return DynamicWindow(load(config_dir / "dynamic_window.yaml", DwConfig, section="dynamic_window"), model)
    raise ValueError(f"unknown short-term layer {name!r} (bcmpc or dw)")
