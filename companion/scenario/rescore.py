"""Score a run again from the tracks its metrics JSON carries (no re-run): after a change of the scorer or of
config/scoring.yaml, or to score a run with other parameters.

The metrics JSON (companion/scenario/report.py ``metrics``) holds own ship and every target at 1 s
(``tracks``) and the encounter each target was scored as (``colregs_score``); this reads both back into the
arrays ``score_run`` takes. Pure apart from :func:`rescore_file`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from companion.scenario.scoring import Encounter, RunScore, ScoringConfig, score_run


def tracks_from_metrics(m: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """(t (T,), own (T, 4), traffic (V, T, 4), names) from a metrics dict; rows north, east, course rad, speed.
    Raises ValueError naming what is missing or inconsistent."""
    tr = m.get("tracks")
    if not isinstance(tr, dict) or "own" not in tr or "traffic" not in tr:
        raise ValueError("metrics JSON has no 'tracks' (own and traffic at 1 s): written before tracks were "
                         "kept, or not a scenario metrics file")
    cols = tr.get("columns")
    if cols != ["t_s", "north_m", "east_m", "course_deg", "speed_mps"]:
        raise ValueError(f"tracks: unexpected columns {cols}")
    own = np.asarray(tr["own"], dtype=float)
    names = list(tr["traffic"])
    rows = [np.asarray(tr["traffic"][n]["samples"], dtype=float) for n in names]
    for n, r in zip(names, rows, strict=True):
        if r.shape != own.shape or not np.array_equal(r[:, 0], own[:, 0]):
            raise ValueError(f"tracks: target {n!r} is not sampled at own ship's times")

    def state(a: np.ndarray) -> np.ndarray:
        return np.column_stack([a[:, 1], a[:, 2], np.radians(a[:, 3]), a[:, 4]])

    traffic = np.stack([state(r) for r in rows]) if rows else np.zeros((0, len(own), 4))
    return own[:, 0], state(own), traffic, names


def rescore(m: dict, cfg: ScoringConfig) -> RunScore:
    """The run's protocol score under ``cfg``, each target with the encounter it was scored as before, course
    changes measured from own ship's route where the file has it (``tracks.route_ne``; older files: from the
    course at the start)."""
    t, own, traffic, names = tracks_from_metrics(m)
    before = {e["name"]: e["encounter"] for e in (m.get("colregs_score") or {}).get("encounters", [])}
    encounters = [Encounter(before[n]) if n in before else None for n in names]
    route = m["tracks"].get("route_ne")
    return score_run(t, own, traffic, cfg, names=names, encounters=encounters,
                     route_ne=np.asarray(route, dtype=float) if route else None)


def rescore_file(path: Path, cfg: ScoringConfig, write: bool = False) -> tuple[dict, dict]:
    """(old, new) ``colregs_score`` of the metrics JSON at ``path``; ``write`` stores the new one in the file."""
    m = json.loads(Path(path).read_text())
    new = rescore(m, cfg).to_dict()
    old = m.get("colregs_score") or {}
    if write:
        m["colregs_score"] = new
        Path(path).write_text(json.dumps(m, indent=2) + "\n")
    return old, new


def summary(name: str, old: dict, new: dict) -> str:
    """One line per file: each encounter's score before -> now (and SERIOUS)."""
    was = {e["name"]: e for e in old.get("encounters", [])}

    def one(e: dict) -> str:
        b = was.get(e["name"])
        prev = f"{b['score']:.2f} -> " if b is not None and math.isfinite(b["score"]) else ""
        return f"{e['name']} ({e['rule']}) {prev}{e['score']:.2f}{' SERIOUS' if e['serious'] else ''}"

    return f"{name}: " + ", ".join(one(e) for e in new["encounters"])
