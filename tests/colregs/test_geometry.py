"""Geometric situation regions (Paper I Fig. 5 after Tam & Bucknall)."""

import math

import numpy as np
import pytest

from companion.colregs.geometry import (
    BEARING_SECTORS,
    COURSE_SECTORS,
    SITUATION_TABLE,
    Situation,
    bearing_sector,
    course_sector,
    geometric_situation,
)

TH = (math.radians(22.5), math.radians(90.0), math.radians(112.5))
S = Situation


@pytest.mark.parametrize("beta_deg,sector", [
    (0, "AHEAD"), (22.4, "AHEAD"), (22.5, "STBD_BOW"), (89.9, "STBD_BOW"), (90, "STBD_QTR"), (112.4, "STBD_QTR"),
    (112.5, "ASTERN"), (180, "ASTERN"), (-180, "ASTERN"), (-112.5, "ASTERN"), (-112.4, "PORT_QTR"),
    (-90, "PORT_QTR"), (-89.9, "PORT_BOW"), (-22.5, "PORT_BOW"), (-22.4, "AHEAD"),
])
def test_bearing_sectors(beta_deg, sector):
    assert BEARING_SECTORS[int(bearing_sector(math.radians(beta_deg), TH))] == sector


@pytest.mark.parametrize("alpha_deg,sector", [
    (0, "SAME"), (67.4, "SAME"), (-67.4, "SAME"), (67.5001, "STBD_1"), (90, "STBD_2"), (157.4, "STBD_2"),
    (157.5001, "RECIP"), (180, "RECIP"), (-157.5001, "RECIP"), (-157.4, "PORT_2"), (-90, "PORT_2"), (-89.9, "PORT_1"),
    (-67.5001, "PORT_1"),
])
def test_course_sectors(alpha_deg, sector):
    assert COURSE_SECTORS[int(course_sector(math.radians(alpha_deg), TH))] == sector


@pytest.mark.parametrize("beta,alpha,expected", [
    (0, 180, S.HO), (10, -175, S.HO), (-15, 165, S.HO),     # reciprocal ahead
    (45, -90, S.GW), (30, -130, S.GW), (100, -80, S.GW),    # crossing from starboard
    (-45, 90, S.SO), (-30, 130, S.SO), (-100, 80, S.SO),    # crossing from port
    (0, 0, S.OT), (180, 0, S.OT), (60, 30, S.OT),           # same general course
    (60, 120, S.SF), (-60, -120, S.SF),                     # on a side, heading away from own track
])
def test_situations_when_approaching(beta, alpha, expected):
    got = geometric_situation(math.radians(beta), math.radians(alpha), 100.0, TH)
    assert Situation(int(got)) is expected


def test_moving_away_is_safe_everywhere():
    beta, alpha = np.meshgrid(np.linspace(-np.pi, np.pi, 73), np.linspace(-np.pi, np.pi, 73))
    assert np.all(geometric_situation(beta, alpha, -1.0, TH) == S.SF)
    assert np.any(geometric_situation(beta, alpha, 0.0, TH) != S.SF)  # t_CPA = 0 counts as approaching


def test_table_is_mirror_symmetric_with_gw_and_so_swapped():
    mirror_b = [0, 5, 4, 3, 2, 1]  # AHEAD, STBD_BOW<->PORT_BOW, STBD_QTR<->PORT_QTR, ASTERN
    mirror_c = [0, 5, 4, 3, 2, 1]  # SAME, STBD_1<->PORT_1, STBD_2<->PORT_2, RECIP
    swap = {S.GW: S.SO, S.SO: S.GW}
    for b in range(6):
        for c in range(6):
            here = Situation(int(SITUATION_TABLE[b, c]))
            there = Situation(int(SITUATION_TABLE[mirror_b[b], mirror_c[c]]))
            assert swap.get(here, here) is there, (BEARING_SECTORS[b], COURSE_SECTORS[c])
