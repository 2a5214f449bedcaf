"""COLREGs interpretation (Paper I Sec. 4.2): CPA, geometric situation, a state machine per track."""

from companion.colregs.config import ColregsConfig, StateOverride, load_colregs_config
from companion.colregs.geometry import Situation
from companion.colregs.interpreter import (
    ColregsInterpreter,
    ColregsUpdate,
    SituationChange,
    TrackSituation,
    format_message,
    label_word,
)

__all__ = [
    "ColregsConfig", "ColregsInterpreter", "ColregsUpdate", "Situation", "SituationChange", "StateOverride",
    "TrackSituation", "format_message", "label_word", "load_colregs_config",
]
