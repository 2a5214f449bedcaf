"""Noisy tracks (Paper F radar: course error up to +-20 deg) must not make the labels chatter.

Each encounter's ideal label history has 2 changes (SF -> X -> SF). Measured over seeded encounters
with miss distances 0..1200 m (some right at the 900 m entry threshold); the numbers are in
docs/colregs.md. Kept small for speed: 12 encounters per kind.
"""

import numpy as np
import pytest

from companion.colregs import ColregsConfig
from companion.colregs.encounters import flip_statistics

SEEDS = range(12)


@pytest.mark.parametrize("kind", ["head-on", "crossing", "overtaking"])
def test_default_machine_does_not_chatter_under_radar_noise(kind):
    flips = flip_statistics(kind, SEEDS, ColregsConfig())
    assert max(flips) <= 2, flips


@pytest.mark.parametrize("kind", ["head-on", "crossing", "overtaking"])
def test_without_hysteresis_labels_flip(kind):
    with_h = np.array(flip_statistics(kind, SEEDS, ColregsConfig()))
    without = np.array(flip_statistics(kind, SEEDS, ColregsConfig(hysteresis=False)))
    assert without.mean() > 4.0 * with_h.mean()
    assert np.all(without >= with_h)


def test_paper_thresholds_alone_chatter_in_crossings():
    """Why exit_confirm_s exists: Table 2's 20 s t_CPA exit margin is inside the t_CPA noise of a crossing."""
    paper = np.array(flip_statistics("crossing", SEEDS, ColregsConfig(exit_confirm_s=0.0)))
    assert paper.mean() > 3.0
