"""One short closed-loop profile on the real SITL boat (lock-step) and the report of the command."""

import pytest

from companion.cli import main
from companion.control.config import ControlConfig
from companion.control_test import PROFILES, run_profile
from companion.model.vessel_model import load_vessel_model
from sitl.boat import load_boat_config


def test_ff_fb_c_beats_fb_c_on_a_short_paper_e_profile():
    cfg = ControlConfig()
    model = load_vessel_model(cfg.vessel_path())
    boat = load_boat_config()
    m = {law: run_profile(PROFILES["E2"], law, "calm", model, cfg, boat, duration_s=90.0).metrics(cfg, PROFILES["E2"])
         for law in ("FF-FB-C", "FB-C")}
    # speed step 6 -> 12 m/s and a 60 deg course change in calm sea with the SITL's 0.2 s delay
    assert m["FF-FB-C"].iae < 0.6 * m["FB-C"].iae
    assert m["FF-FB-C"].iaew < 0.6 * m["FB-C"].iaew


def test_command_writes_tables_and_plots(tmp_path, capsys):
    rc = main(["control-test", "--tests", "E1", "--sea", "calm", "--duration-s", "40", "--delays",
               "--out", str(tmp_path)])
    assert rc == 0
    text = (tmp_path / "tables.md").read_text()
    assert "| E1 | calm | FF-FB-C |" in text and "ratio FB-C / FF-FB-C" in text
    assert (tmp_path / "E1_calm.png").stat().st_size > 10_000
    assert "Paper E Table 2" in capsys.readouterr().out


def test_unknown_controller_is_refused(tmp_path):
    with pytest.raises(SystemExit):
        main(["control-test", "--tests", "X9"])
    assert main(["control-test", "--controllers", "PID", "--out", str(tmp_path)]) == 2
