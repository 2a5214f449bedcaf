"""wrap_pi's float path (the lock-step driver calls it ~10^5 times a run) gives the array path's value bit for
bit: the same float operations on every kind of angle, -0.0, multiples of pi and huge values included."""

import numpy as np

from companion.geo import wrap_pi


def test_the_float_path_equals_the_array_path_bit_for_bit():
    rng = np.random.default_rng(15)
    angles = np.concatenate([rng.uniform(-50.0, 50.0, 20000), rng.uniform(-1e9, 1e9, 2000),
                             rng.uniform(-1e-9, 1e-9, 2000), np.arange(-8, 9) * np.pi, [0.0, -0.0, 1e300, -1e300]])
    floats = np.array([wrap_pi(float(a)) for a in angles])
    arrays = wrap_pi(angles)
    assert floats.tobytes() == arrays.tobytes()
    assert all(type(wrap_pi(float(a))) is float for a in angles[:10])
    assert ((floats >= -np.pi) & (floats < np.pi)).all()
