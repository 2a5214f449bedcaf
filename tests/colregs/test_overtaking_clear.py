"""Rule 13(d) in the interpreter: the overtaking own ship keeps OT until finally past and clear
(``ot_clear_range_m``), not only until the paper's exit criterion (t_CPA < -20 s) holds."""

from __future__ import annotations

import dataclasses

from companion.colregs.config import load_colregs_config
from companion.colregs.interpreter import ColregsInterpreter
from companion.state import Track, VesselState


def _run(cfg) -> list[tuple[float, str, float]]:
    """Own ship 5 m/s north overtakes a 2 m/s vessel 500 m ahead, 150 m to starboard of her line; label
    changes as (time, label, range)."""
    interp = ColregsInterpreter(cfg)
    out = []
    for t in range(0, 700):
        own = VesselState(float(t), 5.0 * t, -150.0, 5.0, 0.0, 0.0, 0.0)
        tr = Track(1, float(t), 500.0 + 2.0 * t, 0.0, 2.0, 0.0)
        up = interp.update(own, [tr])
        for ev in up.events:
            out.append((float(t), ev.label.name, up.situations[1].range_m))
    return out


def test_overtaking_label_holds_until_past_and_clear():
    cfg = load_colregs_config()
    changes = _run(cfg)
    assert changes[0][1] == "OT" and changes[1][1] == "SF"
    t_sf, _, rng = changes[1]
    assert rng >= cfg.ot_clear_range_m and 5.0 * t_sf - (500.0 + 2.0 * t_sf) > 500.0  # well ahead of her
    # the paper's exit criterion alone left OT while she was still close ahead (~30 m past her beam + 10 s)
    paper = _run(dataclasses.replace(cfg, ot_clear_range_m=0.0))
    assert paper[1][1] == "SF" and paper[1][2] < 300.0 and paper[1][0] < t_sf
