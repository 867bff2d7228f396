"""The sweep and campaign configurations: the grid, the designs, and every bad input as one
line before any work."""

import math
import tomllib

import numpy as np
import pytest

from psp3_pin import Psp3Params
from psp3_pin.sweep import ConfigError, load_sweep
from psp3_pin.sweep.campaign_config import parse_campaign
from psp3_pin.sweep.config import parse_sweep
from psp3_pin.sweep.designs import Designs, column_names

GRID = """
[sweep]
trajectories = ["seed"]
seed = 3
[grid]
rail_radii = [0.16, 0.18, [0.17, 0.18, 0.19]]
b_limits = [[0.05, 0.25], [0.05, 0.35]]
slider_mass = {min = 0.3, max = 0.7, n = 5}
platform_mass = {min = 0.8, max = 1.2, n = 5}
"""


def parse(text):
    return parse_sweep(tomllib.loads(text), "t.toml")


def test_full_factorial_crossed_with_a_seeded_latin_hypercube():
    cfg = parse(GRID)
    d = Designs.from_config(cfg)
    assert d.count == 3 * 2 * 5
    rows = [d.changes(k) for k in range(d.count)]
    # a scalar sets all three; a list of three is kept
    assert {r["rail_radii"] for r in rows} == {(0.16,) * 3, (0.18,) * 3, (0.17, 0.18, 0.19)}
    assert {r["b_limits"] for r in rows} == {(0.05, 0.25), (0.05, 0.35)}
    # every combination of the lists appears with every hypercube point exactly once
    combos = {(r["rail_radii"], r["b_limits"], r["slider_mass"]) for r in rows}
    assert len(combos) == 30
    # Latin hypercube: each of the n strata of each range holds exactly one point
    for name, lo, hi in (("slider_mass", 0.3, 0.7), ("platform_mass", 0.8, 1.2)):
        values = np.unique([r[name] for r in rows])
        assert values.size == 5
        strata = np.floor((values - lo) / (hi - lo) * 5).astype(int)
        assert sorted(strata) == [0, 1, 2, 3, 4]
    # seeded: the same designs again, others with another seed
    assert Designs.from_config(cfg).changes(7) == rows[7]
    other = Designs.from_config(parse(GRID.replace("seed = 3", "seed = 4")))
    assert other.changes(0)["slider_mass"] != rows[0]["slider_mass"]
    assert column_names(cfg.axes) == [
        "rail_radii_1", "rail_radii_2", "rail_radii_3", "b_limits_1", "b_limits_2",
        "slider_mass", "platform_mass"]
    for r in rows:
        Psp3Params(**r)  # every design is a valid robot
    with pytest.raises(IndexError):
        d.changes(30)


def test_the_example_file_loads():
    from common import ROOT

    cfg = load_sweep(ROOT / "examples" / "sweep.toml")
    assert cfg.screw is not None and cfg.screw.lead == 0.005
    assert Designs.from_config(cfg).count == 12


@pytest.mark.parametrize("text, words", [
    ("[grid]\nslider_mas = [0.5]", ["unknown parameter 'slider_mas'", "valid names:",
                                     "slider_mass", "rail_radii"]),
    ("[grid]\nslider_mass = [0.5, -0.1]", ["slider_mass value 2 (-0.1)", "must be >= 0 kg"]),
    ("[grid]\nangle_limit = {min = 0.1, max = 2.0, n = 3}", ["angle_limit max = 2.0",
                                                            "(0, pi/2)"]),
    ("[grid]\n", ["[grid] table is missing or empty"]),
    ("[sweep]\nsamples = 10", ["[grid] table is missing or empty"]),
    ("[grid]\nslider_mass = []", ["slider_mass is an empty list"]),
    ("[grid]\nslider_mass = ['a']", ["slider_mass: 'a' is not a number"]),
    ("[grid]\nslider_mass = [true]", ["slider_mass: True is not a number"]),
    ("[grid]\nrail_radii = [[0.1, 0.2]]", ["rail_radii: [0.1, 0.2] is not a number (all "
                                           "three) or 3 numbers"]),
    ("[grid]\nb_limits = {min = 0.1, max = 0.2, n = 2}", ["b_limits: a range needs a scalar"]),
    ("[grid]\nslider_mass = {min = 0.7, max = 0.3, n = 2}", ["min < max"]),
    ("[grid]\nslider_mass = {min = 0.3, max = 0.7}", ["a range is {min, max, n}"]),
    ("[grid]\nslider_mass = {min = 0.3, max = 0.7, n = 0}", ["n = 0 must be an integer"]),
    ("[grid]\nslider_mass = {min = 0.3, max = 0.7, n = 2}\n"
     "platform_mass = {min = 1, max = 2, n = 3}", ["must share one n"]),
    ("grid = 3", ["[grid] table is missing or empty"]),
    ("[grid]\nslider_mass = [0.5]\n[sweep]\nsamples = 'many'", ["samples = 'many'",
                                                                 "expected an integer"]),
    ("[grid]\nslider_mass = [0.5]\n[sweep]\nchunk_size = 0", ["chunk_size = 0"]),
    ("[grid]\nslider_mass = [0.5]\n[sweep]\nworkerz = 2", ["unknown key 'workerz'",
                                                            "valid keys"]),
    ("[grid]\nslider_mass = [0.5]\n[sweep]\ntrajectories = ['nope.csv']",
     ["trajectory 'nope.csv' is neither seed, aggressive nor a CSV file"]),
    ("[grid]\nslider_mass = [0.5]\n[sweep]\ntrajectories = []", ["non-empty list"]),
    ("[grid]\nslider_mass = [0.5]\n[screw]\nlead = 5.0", ["[screw] invalid parameter lead"]),
    ("[grid]\nslider_mass = [0.5]\n[screw]\nefficiency = 0.9", ["[screw] needs lead"]),
    ("[grid]\nslider_mass = [0.5]\n[extra]\nx = 1", ["unknown key 'extra'"]),
    ("sweep = [1]\n[grid]\nslider_mass = [0.5]", ["[sweep] must be a table"]),
])
def test_bad_sweep_config_is_one_line(text, words):
    with pytest.raises(ConfigError) as err:
        parse(text)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("t.toml: ")
    for w in words:
        assert w in msg


def test_a_combination_invalid_only_together_is_left_to_the_design():
    # a_limits (0.1, 0.3) is refused with the seed's home_a (0.5): decided per design
    cfg = parse("[grid]\na_limits = [[0.1, 0.3], [0.2, 0.8]]\nhome_a = [0.25, 0.5]")
    assert Designs.from_config(cfg).count == 4


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_sweep(tmp_path / "none.toml")
    with pytest.raises(ConfigError, match="is a directory"):
        load_sweep(tmp_path)
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid\nx = 1")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_sweep(bad)
    csv = tmp_path / "m.csv"
    csv.write_text("t,a1,a2,a3\n")
    ok = tmp_path / "ok.toml"
    ok.write_text("[sweep]\ntrajectories = ['m.csv']\n[grid]\nslider_mass = 0.5\n")
    assert load_sweep(ok).trajectories == (str(csv),)  # relative to the config's folder


def test_canonical_form_tells_configs_apart():
    a, b = parse(GRID), parse(GRID.replace("n = 5", "n = 6"))
    assert a.canonical() == parse(GRID).canonical() != b.canonical()
    # workers and csv change nothing in the results
    assert parse(GRID + "\n").canonical() == parse(
        GRID.replace("seed = 3", "seed = 3\nworkers = 7\ncsv = true")).canonical()


CAMPAIGN = """
[campaign]
runs = 6
[true]
payload_mass = {uniform = [0.0, 0.3]}
slider_mass = {normal = [0.5, 0.02]}
viscous = 1.5
[errors]
initial = {normal = [0.0, 0.002]}
force_noise = 0.1
"""


def test_campaign_config_and_draws():
    from psp3_pin.sweep.campaign import draw_runs

    cfg = parse_campaign(tomllib.loads(CAMPAIGN), "c.toml")
    runs = draw_runs(cfg)
    assert all(v.shape == (6,) for v in runs.values())
    assert np.all((runs["payload_mass"] >= 0) & (runs["payload_mass"] <= 0.3))
    assert np.all(runs["viscous"] == 1.5) and np.all(runs["coulomb"] == 0.0)
    assert np.all(runs["payload_offset_x"] == 0.0)
    assert np.std(runs["initial_error_1"]) > 0
    again = draw_runs(cfg)
    assert all(np.array_equal(runs[k], again[k]) for k in runs)  # seeded
    assert cfg.coulomb_velocity == 1e-4  # the default tanh velocity of the Coulomb friction
    assert "coulomb_velocity" not in runs  # a number, not drawn
    given = CAMPAIGN.replace("viscous = 1.5", "viscous = 1.5\ncoulomb_velocity = 5e-4")
    assert parse_campaign(tomllib.loads(given), "c.toml").coulomb_velocity == 5e-4


@pytest.mark.parametrize("text, words", [
    ("[true]\npayload = 1", ["unknown key 'payload'", "payload_mass"]),
    ("[true]\nslider_mass = {normal = [0.5, -1]}", ["std -1 must be >= 0"]),
    ("[true]\nviscous = {gauss = [0, 1]}", ["expected a number, {normal"]),
    ("[true]\nviscous = {uniform = [2, 1]}", ["min <= max"]),
    ("[campaign]\nruns = 0", ["runs = 0"]),
    ("[campaign]\nduration = 0", ["duration = 0", "(0, 3600]"]),
    ("[campaign]\ntrajectory = 'x.csv'", ["neither seed, aggressive nor a CSV file"]),
    ("[controller]\nkp = -1", ["kp = -1"]),
    ("[true]\ncoulomb_velocity = 0", ["coulomb_velocity = 0", "(0, 1]"]),
    ("[true]\ncoulomb_velocity = {uniform = [0, 1]}", ["coulomb_velocity"]),
    ("[errors]\nforce_noise = 'lots'", ["force_noise = 'lots'"]),
])
def test_bad_campaign_config_is_one_line(text, words):
    with pytest.raises(ConfigError) as err:
        parse_campaign(tomllib.loads(text), "c.toml")
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_distribution_draws_follow_their_law():
    from psp3_pin.sweep.campaign_config import Distribution

    rng = np.random.default_rng(0)
    x = Distribution("normal", 2.0, 0.5).draw(rng, 20000)
    assert abs(x.mean() - 2.0) < 0.02 and abs(x.std() - 0.5) < 0.02
    u = Distribution("uniform", -1.0, 3.0).draw(rng, 20000)
    assert u.min() >= -1.0 and u.max() <= 3.0 and abs(u.mean() - 1.0) < 0.05
    assert math.isclose(float(Distribution("fixed", 0.7, 0.7).draw(rng, 3)[1]), 0.7)
