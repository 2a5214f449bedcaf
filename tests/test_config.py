"""The shared config loader: typed values, and errors that name file and key."""

from dataclasses import dataclass

import pytest

from companion.config import ConfigError, from_mapping, load, param


@dataclass(frozen=True)
class Inner:
    period_s: float = param(2.4, min=0.1, max=60.0)


@dataclass(frozen=True)
class Outer:
    name: str = "radar"
    inner: Inner = param(default_factory=Inner)
    gains: tuple[float, float] = (1.0, 2.0)
    mode: str = param("direct", choices=("direct", "guided"))


def test_defaults_and_nested_values(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("radar:\n  inner: {period_s: 3}\n  gains: [0.5, 4]\n")
    cfg = load(f, Outer, section="radar")
    assert cfg.inner.period_s == 3.0 and isinstance(cfg.inner.period_s, float)
    assert cfg.gains == (0.5, 4.0)
    assert cfg.mode == "direct"


def test_typo_names_file_key_and_suggestion(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("radar:\n  inner: {perod_s: 3}\n")
    with pytest.raises(ConfigError) as exc:
        load(f, Outer, section="radar")
    msg = str(exc.value)
    assert str(f) in msg and "radar.inner.perod_s" in msg and "period_s" in msg


@pytest.mark.parametrize(
    "data, fragment",
    [
        ({"inner": {"period_s": 0.0}}, "below the minimum"),
        ({"inner": {"period_s": "fast"}}, "expected a number"),
        ({"gains": [1.0]}, "expected 2 values"),
        ({"mode": "auto"}, "not one of"),
        ({"inner": {"period_s": float("nan")}}, "finite"),
    ],
)
def test_bad_values_are_rejected(data, fragment):
    with pytest.raises(ConfigError, match=fragment):
        from_mapping(Outer, data, source="x.yaml")


def test_invalid_yaml_names_file(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="bad.yaml: invalid YAML"):
        load(f, Outer)
