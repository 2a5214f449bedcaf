"""Typed configuration of the control layer (``config/control.yaml``).

Every paper tuning parameter has an entry whose default is the paper's value:
Paper E eq. (20) for the course laws, Paper B Table 3 for the yaw-rate laws,
Paper B Sec. 5.1 for the reference filters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from companion.config import CONFIG_DIR, load, param
from companion.control.core import Saturation
from companion.control.reference_filters import ReferenceFilterConfig
from companion.control.speed_course import COURSE_LAWS, CourseGains
from companion.control.speed_yaw_rate import YAW_RATE_LAWS, PIGains

ALL_LAWS: tuple[str, ...] = COURSE_LAWS + YAW_RATE_LAWS


@dataclass(frozen=True)
class SeaStateGains:
    """Paper B Table 3, one sea state. FF has no feedback gains."""

    fb: PIGains = param(default_factory=PIGains)
    ff_fb: PIGains = param(default_factory=PIGains)
    fbl: PIGains = param(default_factory=PIGains)

    def for_law(self, law: str) -> PIGains:
        return {"FB": self.fb, "FF": PIGains(0.0, 0.0, 0.0, 0.0), "FF-FB": self.ff_fb, "FBL": self.fbl}[law]


def _slight() -> SeaStateGains:
    return SeaStateGains(fb=PIGains(0.15, 1.0, 0.01, 0.25), ff_fb=PIGains(0.1, 0.5, 0.0067, 0.125),
                         fbl=PIGains(0.1, 0.5, 0.0067, 0.125))


@dataclass(frozen=True)
class YawRateGainTable:
    """Paper B Table 3 (calm: the paper's K_i,r = 0.5 was by its own account too high; kept as published)."""

    calm: SeaStateGains = param(default_factory=SeaStateGains)
    slight: SeaStateGains = param(default_factory=_slight)

    def for_law(self, law: str, sea_state: str) -> PIGains:
        if sea_state not in ("calm", "slight"):
            raise ValueError(f"sea state must be 'calm' or 'slight', got {sea_state!r}")
        return getattr(self, sea_state).for_law(law)


@dataclass(frozen=True)
class MetricsConfig:
    """Normalisation of Paper B eq. (25) / Paper E eq. (21): spans of the expected operating space."""

    speed_span_mps: float = param(18.0, min=0.1, doc="U_bar = U / span (Paper E: 18 m/s)")
    yaw_rate_span_rps: float = param(0.6, min=1e-3, doc="r_bar = r / span (r in [-0.3, 0.3] rad/s)")
    course_span_rad: float = param(2 * math.pi, min=1e-3, doc="chi_bar = chi / span (Paper E: 2 pi)")


@dataclass(frozen=True)
class ControlConfig:
    """The ``control`` section of config/control.yaml."""

    vessel_file: str = param("vessels/sitl_boat.yaml", doc="vessel model, relative to config/ (or absolute)")
    period_s: float = param(0.1, min=0.005, max=1.0, doc="controller period")
    law: str = param("FF-FB-C", choices=ALL_LAWS, doc="default law: FF-FB-C (Paper E)")
    sea_state: str = param("slight", choices=("calm", "slight"), doc="which Paper B Table 3 column")
    reference_filter: ReferenceFilterConfig = param(default_factory=ReferenceFilterConfig)
    speed_course: CourseGains = param(default_factory=CourseGains)
    speed_yaw_rate: YawRateGainTable = param(default_factory=YawRateGainTable)
    saturation: Saturation = param(default_factory=Saturation)
    metrics: MetricsConfig = param(default_factory=MetricsConfig)

    def vessel_path(self) -> Path:
        p = Path(self.vessel_file)
        return p if p.is_absolute() else CONFIG_DIR / p


DEFAULT_CONTROL_FILE = CONFIG_DIR / "control.yaml"


def load_control_config(path: str | Path = DEFAULT_CONTROL_FILE) -> ControlConfig:
    """Read the ``control`` section of ``path``."""
    return load(path, ControlConfig, section="control")
