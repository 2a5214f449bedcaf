"""A fixed mid-level NLP input shared by the solver-variant tests (compiled, fatrop): same problem, same start."""

from __future__ import annotations

import numpy as np

from companion.planning.mid_level.nlp import MOVING_PARAMS, STATIC_PARAMS, MidLevelNlp, NlpInput


def head_on_input(nlp: MidLevelNlp, n: int) -> tuple[NlpInput, np.ndarray]:
    """Own ship north at 10 m/s, a vessel 1500 m ahead coming south (head-on, constrained), a static
    ellipse to the east, over ``n`` steps; the guess is the straight line through the vessel's ellipse."""
    p_ref = np.column_stack([100.0 * np.arange(1, n + 1), np.zeros(n)])
    mov = np.zeros((nlp.m_max, MOVING_PARAMS))
    mov[0] = (1500.0, 0.0, -5.0, 0.0, -1.0, 0.0, 1.0, 1.0, 0.0)
    sta = np.zeros((nlp.d_max, STATIC_PARAMS))
    sta[0] = (300.0, 900.0, 1 / 300.0, 1 / 200.0, 1.0, 0.0, 1.0)
    inp = NlpInput(np.zeros(3), 10.0, 0.0, np.zeros(2), p_ref, mov, sta, 1.0)
    eta = np.vstack([np.concatenate([[0.0], p_ref[:, 0]]), np.zeros(n + 1), np.zeros(n + 1)])
    x0 = nlp.join({"eta": eta, "xr": np.vstack([np.full(n, 10.0), np.zeros(n)]), "omega": np.zeros((2, n)),
                   "mu": np.zeros((2, n)), "xi": np.zeros((nlp.m_max, n))})
    return inp, x0
