"""Hostile JSON and TOML inputs of psp3: one line, exit status 2, never a traceback (issue 27).

A model file (``psp3 inverse-dynamics --model``) or a sweep configuration nested 100,000 deep
made the parsers raise ``RecursionError`` with a traceback and exit 1, which the README keeps
for "a check failed".
"""

import subprocess
import sys

import pytest
from common import ROOT, one_line_error

from psp3_pin import Psp3
from psp3_pin.cli import main
from psp3_pin.identification.model_file import (
    MAX_MODEL_BYTES,
    ModelFileError,
    model_cut,
    read_model,
)

DEPTH = 100_000


@pytest.fixture
def deep_json(tmp_path):
    path = tmp_path / "model.json"
    path.write_text("[" * DEPTH + "]" * DEPTH)
    return path


def test_a_deep_model_file_is_a_one_line_error(deep_json):
    robot = Psp3()
    with pytest.raises(ModelFileError) as info:
        read_model(deep_json, robot.params, "spherical", robot.chain("spherical"))
    assert str(info.value) == (f"--model {deep_json}: not a model file: its JSON is nested too "
                               "deeply (a model file is nested 4 levels)")
    assert model_cut(deep_json) is None


@pytest.mark.parametrize("text", ['{"a":' * DEPTH + "1" + "}" * DEPTH, "[" * DEPTH])
def test_psp3_inverse_dynamics_exits_2_on_a_deep_model(tmp_path, capsys, text):
    path = tmp_path / "m.json"
    path.write_text(text)
    out = tmp_path / "f.csv"
    assert main(["inverse-dynamics", "-t", "seed", "--model", str(path), "-o", str(out)]) == 2
    line = one_line_error(capsys)
    assert line.startswith(f"psp3 inverse-dynamics: error: --model {path}: ")
    assert not out.exists()


def test_a_model_file_beyond_the_size_limit_is_refused_unread(tmp_path, monkeypatch):
    import psp3_pin.identification.model_file as model_file

    path = tmp_path / "big.json"
    path.write_text("{}" + " " * 100)
    monkeypatch.setattr(model_file, "MAX_MODEL_BYTES", 10)
    robot = Psp3()
    with pytest.raises(ModelFileError, match="too large: 102 bytes"):
        read_model(path, robot.params, "spherical", robot.chain("spherical"))
    assert MAX_MODEL_BYTES >= 1_000_000


def test_a_deep_sweep_configuration_exits_2(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * DEPTH + "]" * DEPTH + "\n")
    assert main(["sweep", "--config", str(path), "--output", str(tmp_path / "out")]) == 2
    assert one_line_error(capsys) == (f"psp3 sweep: error: {path}: not a configuration: its "
                                      "TOML is nested too deeply (a configuration is nested 2 "
                                      "levels)")


def test_the_real_command_prints_one_line(deep_json, tmp_path):
    # the console entry point in a process of its own: no traceback, status 2
    result = subprocess.run([sys.executable, "-m", "psp3_pin", "inverse-dynamics", "-t", "seed",
                             "--model", str(deep_json), "-o", str(tmp_path / "f.csv")],
                            capture_output=True, text=True, cwd=ROOT, timeout=120, check=False)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("exc", [ModelFileError("m" * 10**6), OSError(2, "x\n" * 10**5)])
def test_psp3_caps_every_error_line(capsys, monkeypatch, exc):
    # whatever a command raises, the one line psp3 prints is bounded (noc.errors.one_line)
    from noc.errors import MAX_MESSAGE
    from psp3_pin.cli import params

    def run(args):
        raise exc

    monkeypatch.setattr(params, "run", run)
    assert main(["params"]) == 2
    line = one_line_error(capsys)
    assert line.startswith("psp3 params: error: ") and len(line) <= MAX_MESSAGE + 40
