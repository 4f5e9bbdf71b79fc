"""The console script: main job on the EBZ200 preset, preset export, errors."""

import subprocess
import sys
import tomllib

import pytest

from roadform.cli import main
from roadform.presets import EBZ200


def test_main_job_prints_dynamics_load_swing_and_roof(tmp_path, capsys):
    assert main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "63945 kg m^2" in out
    assert "5.11183e+08 N/m" in out
    assert "8.1111 Hz" in out
    assert "4.985e-06" in out
    assert "all but undamped" in out
    assert "42 picks on 3 lines" in out and "power 170 kW" in out
    assert "paper-calibrated load     -1.230 .. +4.720 deg" in out
    assert "R_max   103.86 mm" in out and "R_max   453.13 mm" in out
    assert "3-D roadway" in out and "steady window" in out and "over-break" in out
    for name in ("swing.png", "roof.png", "roadway.png"):
        png = tmp_path / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 20_000


def test_no_plot_and_config_file(tmp_path, capsys):
    cfg = tmp_path / "my.toml"
    EBZ200.replace(name="MyMachine").to_toml(cfg)
    assert main(["swing", "--config", str(cfg), "--no-plot", "--no-roadway", "--duration", "0.5",
                 "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "MyMachine" in out and "plot saved" not in out and "3-D roadway" not in out
    assert not (tmp_path / "o").exists()


def test_preset_command_round_trips():
    proc = subprocess.run([sys.executable, "-m", "roadform", "preset", "ebz200"],
                          capture_output=True, text=True, check=True)
    assert tomllib.loads(proc.stdout) == EBZ200.to_dict()


def test_errors_exit_nonzero_with_a_message(tmp_path, capsys):
    assert main(["--config", str(tmp_path / "missing.toml"), "--no-plot"]) == 1
    assert "missing.toml" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    text = EBZ200.to_toml().replace("cone_angle_deg = 83.5", "cone_angle_deg = 95.0")
    bad.write_text(text)
    assert main(["--config", str(bad), "--no-plot"]) == 1
    assert "cone_angle_deg" in capsys.readouterr().err
    assert main(["--duration", "-1", "--no-plot"]) == 2
    with pytest.raises(SystemExit):
        main(["--help"])
