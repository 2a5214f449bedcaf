"""A label from a noisy first track (issue 14): Rule 14(c) doubt from the track's course covariance.

Paper F exp. 1 with radar: the first confirmed track of the head-on vessel had its course 30 deg off
(sigma 14 deg) and the machine latched SO for the whole encounter. The interpreter now widens the
head-on course test by the track's course standard deviation (capped), as Rule 14(c) asks ("in any
doubt ... assume that it does exist"); a crossing whose course is known is not affected.
"""

import math

import numpy as np
import pytest

from companion.colregs import ColregsConfig, ColregsInterpreter
from companion.colregs.encounters import Mover, RadarNoise, flip_statistics, label_sequence, track_covariance
from companion.colregs.situation import course_sd_rad
from companion.state import Track

OWN = Mover(0.0, 0.0, 0.0, 5.0)


def _settling_run(target: Mover, error_deg: float, config: ColregsConfig, *, sigma_early_deg: float = 25.0,
                  duration_s: float = 120.0, seed: int = 3) -> list:
    """Feed the interpreter every 1 s a track of ``target`` whose course is ``error_deg`` off for 30 s, then
    settles linearly to a +-2 deg noise by 60 s; its covariance says sigma_early_deg, settling to 2 deg."""
    rng = np.random.default_rng(seed)
    interp, updates = ColregsInterpreter(config), []
    for t in np.arange(0.0, duration_s + 0.5, 1.0):
        w = float(np.clip((60.0 - t) / 30.0, 0.0, 1.0))
        err = math.radians(error_deg * w + rng.uniform(-2.0, 2.0))
        sd = math.radians(max(sigma_early_deg * w, 2.0))
        tr = target.track(1, float(t))
        c, s = math.cos(err), math.sin(err)
        vn, ve = c * tr.v_north_mps - s * tr.v_east_mps, s * tr.v_north_mps + c * tr.v_east_mps
        noisy = Track(track_id=1, time_s=float(t), north_m=tr.north_m, east_m=tr.east_m, v_north_mps=vn,
                      v_east_mps=ve, source="radar", covariance=track_covariance(10.0, target.speed_mps * sd))
        updates.append(interp.update(OWN.own_state(float(t)), [noisy]))
    return updates


@pytest.mark.parametrize("error_deg", [40.0, -40.0])
def test_head_on_from_a_noisy_first_track_is_head_on(error_deg):
    target = Mover(1900.0, 0.0, 180.0, 2.5)  # Paper F exp. 1 at its first track: inside the entry window
    updates = _settling_run(target, error_deg, ColregsConfig())
    assert label_sequence(updates) == ["HO"]
    assert updates[0].events[0].message.startswith("COLREGS 1 HEAD-ON")
    # the defect this guards against: the paper's crisp test latches a crossing label on the first track
    crisp = label_sequence(_settling_run(target, error_deg, ColregsConfig(course_doubt_sigmas=0.0)))
    assert crisp == ["SO" if error_deg < 0 else "GW"]


@pytest.mark.parametrize(("course_deg", "label"), [(-105.0, "GW"), (105.0, "SO"), (-140.0, "GW"), (140.0, "SO")])
def test_a_crossing_whose_course_is_known_keeps_its_label(course_deg, label):
    """Doubt is capped (67.5 deg from reciprocal at most) and shrinks with the covariance: an early 25 deg
    sigma on a 105 deg crossing, or a 2 deg sigma on a 140 deg one, leaves GW / SO."""
    chi = math.radians(course_deg)  # placed to meet own ship at t = 200 s (inside the entry window at once)
    target = Mover(OWN.speed_mps * 200.0 - 5.0 * math.cos(chi) * 200.0, -5.0 * math.sin(chi) * 200.0, course_deg, 5.0)
    sigma = 25.0 if abs(course_deg) == 105.0 else 2.0
    updates = _settling_run(target, 0.0, ColregsConfig(), sigma_early_deg=sigma, duration_s=150.0)
    assert label_sequence(updates) == [label]


def test_course_sigma_from_the_covariance():
    sd_v = 0.5
    tracks = [
        Track(1, 0.0, 0.0, 0.0, 0.0, 5.0, covariance=track_covariance(5.0, sd_v)),      # sigma = sd_v / U
        Track(2, 0.0, 0.0, 0.0, 0.0, 5.0),                                               # truth: no doubt
        Track(3, 0.0, 0.0, 0.0, 0.0, 0.1, covariance=track_covariance(5.0, sd_v)),      # stopped: own course
        Track(4, 0.0, 0.0, 0.0, 0.0, 5.0, covariance=track_covariance(5.0, math.nan)),  # broken: no knowledge
        Track(5, 0.0, 0.0, 0.0, 0.0, 5.0, covariance=((1.0,),)),                        # malformed
    ]
    sd = course_sd_rad(tracks, 0.25)
    assert sd[0] == pytest.approx(sd_v / 5.0)
    assert sd[1] == 0.0 and sd[2] == 0.0
    assert sd[3] == math.pi and sd[4] == math.pi


def test_a_broken_covariance_counts_as_doubt_not_as_an_error():
    """A near-reciprocal vessel (30 deg off) whose covariance is NaN: labelled HO (assume head-on), no exception."""
    target = Mover(1800.0, 0.0, 150.0, 2.5)
    tr = target.track(1, 0.0)
    bad = Track(1, 0.0, tr.north_m, tr.east_m, tr.v_north_mps, tr.v_east_mps,
                covariance=track_covariance(math.nan, math.nan))
    update = ColregsInterpreter().update(OWN.own_state(0.0), [bad])
    assert update.situations[1].label.name == "HO"
    crisp = ColregsInterpreter(ColregsConfig(course_doubt_sigmas=0.0)).update(OWN.own_state(0.0), [bad])
    assert crisp.situations[1].label.name == "SO"


@pytest.mark.parametrize("kind", ["head-on", "crossing", "overtaking"])
def test_no_chatter_with_the_covariance_attached(kind):
    """The +-20 deg radar noise of docs/colregs.md with a consistent covariance: still <= 2 label changes."""
    flips = flip_statistics(kind, range(12), ColregsConfig(), noise=RadarNoise(with_covariance=True))
    assert max(flips) <= 2, flips
