"""A run's bit-exact fingerprint: what a lock-step run produced, without its wall-clock timings.

Speed work on the lock-step path must not change a result: two runs of one scenario and seed agree
bit for bit when their fingerprints are equal. The fingerprint holds the run's metrics without the
compute-time figures, and SHA-256 digests of the raw logs (own ship, traffic, reference, chosen plans,
labels, operator messages, mid-level plans).
"""

from __future__ import annotations

import hashlib
import re

import numpy as np

from companion.scenario.runner import RunLog

#: Metric keys that are wall-clock measurements (they differ between any two runs).
TIMING_KEYS = ("compute_ms", "wall_s", "mid_compute_ms")
#: Compute times in operator texts ("high level: plan ready in 3.1 s ..."): wall clock, not a result.
_TIMING_TEXT = re.compile(r"\bin \d+(\.\d+)? m?s\b")


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(np.asarray(a, dtype=float))
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def strip_timings(m: dict) -> dict:
    """``m`` (the metrics, nested) without its wall-clock figures."""
    return {k: strip_timings(v) if isinstance(v, dict) else v for k, v in m.items() if k not in TIMING_KEYS}


def fingerprint(log: RunLog, metrics: dict) -> dict:
    """The run's timing-free metrics and the digests of its raw logs (equal digests: bit-identical logs)."""
    plans = log.plans
    mids = [r.result for r in log.mid]
    mid_plans = [m.plan for m in mids if getattr(m, "plan", None) is not None]
    return {
        "metrics": strip_timings(metrics),
        "own": _digest(log.own),
        "traffic": _digest(log.traffic),
        "reference": _digest(log.reference),
        "plans": _digest(np.array([p.time_s for p in plans]), *[np.r_[p.chosen_north, p.chosen_east] for p in plans],
                         np.array([(p.all_in_collision, p.switched) for p in plans])),
        "plan_tracks": hashlib.sha256(repr([p.tracks for p in plans]).encode()).hexdigest(),
        "labels": hashlib.sha256(repr((log.labels, log.label_times_s, log.vessel_labels)).encode()).hexdigest(),
        "statuses": hashlib.sha256(repr([(t, sev, _TIMING_TEXT.sub("in <t>", text))
                                         for t, sev, text in log.statuses]).encode()).hexdigest(),
        "mid": hashlib.sha256(repr([(r.time_s, getattr(m, "status", None), getattr(m, "reason", None),
                                     getattr(m, "fallback", None), getattr(m, "iterations", None))
                                    for r, m in zip(log.mid, mids, strict=True)]).encode()).hexdigest(),
        "mid_plans": _digest(*[np.r_[p.times_s, p.north_m, p.east_m, p.sog_mps, p.course_rad] for p in mid_plans]),
    }


def differences(a: dict, b: dict, path: str = "") -> list[str]:
    """Where two fingerprints (or any nested JSON values) differ, exactly (floats compared with ==)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'second' if k not in a else 'first'}")
            else:
                out += differences(a[k], b[k], f"{path}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in differences(x, y, f"{path}[{i}]")]
    same = a == b or (isinstance(a, float) and isinstance(b, float) and a != a and b != b)  # NaN == NaN here
    return [] if same else [f"{path}: {a!r} != {b!r}"]
