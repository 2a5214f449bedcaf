"""The campaign store: one SQLite file (stdlib) holding the campaign's runs and their results.

``tasks`` lists every run of the campaign (key, case, configuration, seed, scenario file, generator
parameters); ``results`` gets one row per finished run as it arrives, committed at once, so a killed campaign
loses at most the runs in flight and a resumed one skips every key already there. ``outcome`` holds the
deterministic metrics (identical whatever the executor), ``timing`` the compute times (not comparable between
machines or loads).
"""

from __future__ import annotations

import json
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS tasks (
    key TEXT PRIMARY KEY, case_id TEXT NOT NULL, config TEXT NOT NULL, seed INTEGER NOT NULL,
    scenario_file TEXT NOT NULL, config_json TEXT NOT NULL, params TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS results (
    key TEXT PRIMARY KEY, outcome TEXT, timing TEXT, error TEXT, worker TEXT, finished_at REAL NOT NULL);
"""


@dataclass(frozen=True)
class Task:
    """One run: a scenario file (and its text, so a remote worker needs no shared disk), a configuration, a
    seed."""

    key: str
    case_id: str
    config: dict[str, Any]
    seed: int
    scenario_file: str
    scenario_text: str
    bcmpc_text: str = ""
    params: dict[str, Any] | None = None


class Store:
    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(str(self.path), timeout=60.0)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.executescript(SCHEMA)
        self.db.commit()

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def set_meta(self, key: str, value: Any) -> None:
        self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, json.dumps(value)))
        self.db.commit()

    def meta(self, key: str, default: Any = None) -> Any:
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return json.loads(row[0]) if row else default

    def add_tasks(self, tasks: list[Task]) -> None:
        self.db.executemany("INSERT OR IGNORE INTO tasks VALUES (?, ?, ?, ?, ?, ?, ?)",
                            [(t.key, t.case_id, t.config["name"], t.seed, t.scenario_file,
                              json.dumps(t.config, sort_keys=True), json.dumps(t.params or {}, sort_keys=True))
                             for t in tasks])
        self.db.commit()

    def done_keys(self) -> set[str]:
        return {r[0] for r in self.db.execute("SELECT key FROM results")}

    def put(self, result: dict[str, Any]) -> None:
        """Store one finished run at once (``key``, ``outcome``, ``timing``, ``error``, ``worker``)."""
        self.db.execute("INSERT OR REPLACE INTO results VALUES (?, ?, ?, ?, ?, ?)",
                        (result["key"], _dump(result.get("outcome")), _dump(result.get("timing")),
                         result.get("error"), result.get("worker"), time.time()))
        self.db.commit()

    def rows(self, keys: set[str] | None = None) -> list[dict[str, Any]]:
        """Every finished run joined with its task, in a stable order (configuration, case, seed)."""
        cur = self.db.execute(
            "SELECT t.key, t.case_id, t.config, t.seed, t.scenario_file, t.config_json, t.params, r.outcome, "
            "r.timing, r.error, r.worker FROM tasks t JOIN results r ON r.key = t.key "
            "ORDER BY t.config, t.case_id, t.seed")
        out = []
        for key, case, cfg, seed, f, cj, params, outcome, timing, error, worker in cur:
            if keys is not None and key not in keys:
                continue
            out.append({"key": key, "case_id": case, "config": cfg, "seed": seed, "scenario_file": f,
                        "config_json": json.loads(cj), "params": json.loads(params),
                        "outcome": json.loads(outcome) if outcome else None,
                        "timing": json.loads(timing) if timing else None, "error": error, "worker": worker})
        return out

    def counts(self) -> tuple[int, int]:
        """(tasks, finished)."""
        n = self.db.execute("SELECT COUNT(*) FROM tasks").fetchone()[0]
        d = self.db.execute("SELECT COUNT(*) FROM results r JOIN tasks t ON t.key = r.key").fetchone()[0]
        return int(n), int(d)


def _dump(x: Any) -> str | None:
    return None if x is None else json.dumps(x, sort_keys=True)
