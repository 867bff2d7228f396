"""The README stays true: its two commands are what CI runs, and its API tour executes."""

import json
import re
from pathlib import Path

ROOT = Path(__file__).parents[1]
README = (ROOT / "README.md").read_text()


def bash_blocks(text):
    return re.findall(r"```bash\n(.*?)```", text, flags=re.S)


def test_readme_gives_exactly_two_commands_and_ci_runs_them_verbatim():
    blocks = [b.strip() for b in bash_blocks(README)]
    assert blocks[:2] == ['pip install . && psp3 demo', 'pip install -e ".[test]" && pytest']
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    for command in blocks[:2]:
        assert command in [line.strip() for line in ci], command


def test_the_api_tour_and_the_simulation_example_run():
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    code = "\n".join(blocks[:2]).replace("aggressive().sample(201)", "aggressive().sample(11)")
    scope = {"__name__": "readme"}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["run"].max_closure_residual < 1e-10


def test_notebooks_are_committed_without_outputs():
    books = sorted((ROOT / "notebooks").glob("*.ipynb"))
    assert len(books) >= 3
    for path in books:
        nb = json.loads(path.read_text())
        for cell in nb["cells"]:
            if cell["cell_type"] == "code":
                assert cell.get("outputs") == [] and cell.get("execution_count") is None, path


def test_public_names_exist():
    import noc
    import psp3_pin

    for module in (noc, psp3_pin):
        assert [n for n in module.__all__ if not hasattr(module, n)] == []


# ---------------------------------------------------------------- every code block runs (issue 19)


def python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_every_python_block_of_the_readme_is_run_by_a_test():
    """The blocks are, in order: the API tour, simulation, noc for your robot, derivatives, sweeps.

    A new block must get its own run below (or join one), so that no example can drift.
    """
    blocks = python_blocks(README)
    assert len(blocks) == 5, "a README code block was added or removed: run it in a test here"
    assert "noc.chain_from_mjcf" in blocks[2] and "inverse_dynamics_derivatives" in blocks[3]
    assert "from psp3_pin.sweep import" in blocks[4]
    for i, block in enumerate(blocks):
        compile(block, f"README.md python block {i + 1}", "exec")


def test_the_noc_for_your_robot_block_runs_on_real_files(tmp_path, monkeypatch):
    """The block's file names stand for any robot: here the five-bar's URDF + YAML and MJCF, the
    four-bar test chain with ``loop_`` frames, and ``model`` the four-bar's tree."""
    import shutil

    import numpy as np
    import pinocchio as pin
    from fourbar import URDF as FOURBAR

    import noc

    five = ROOT / "robots" / "fivebar"
    shutil.copy(five / "fivebar.urdf", tmp_path / "robot.urdf")
    shutil.copy(five / "fivebar.yaml", tmp_path / "robot.yaml")
    shutil.copy(five / "fivebar.xml", tmp_path / "robot.xml")
    (tmp_path / "fourbar.urdf").write_text(FOURBAR)
    tips = FOURBAR.replace("loop_1_point_1", "coupler_tip").replace("loop_1_point_2", "rocker_tip")
    model = pin.buildModelFromXML(tips)
    mjcf = noc.chain_from_mjcf(str(five / "fivebar.xml"))
    qa = mjcf.qa_of(mjcf.q_reference) + 0.1
    dqa, ddqa = np.array([0.3, -0.2]), np.array([1.5, 0.7])
    monkeypatch.chdir(tmp_path)
    scope = {"__name__": "readme", "noc": noc, "model": model, "qa": qa, "dqa": dqa,
             "ddqa": ddqa}
    exec(compile(python_blocks(README)[2], "README.md", "exec"), scope)
    chain, q, tau = scope["chain"], scope["q"], scope["tau"]
    assert np.array_equal(chain.qa_of(q), qa) and np.linalg.norm(chain.residual(q)) < 1e-12
    check = noc.check_constraint_dynamics(chain, qa, dqa, ddqa, q_guess=q)
    assert tau.shape == (2,) and check.ok(1e-9)
    np.testing.assert_allclose(check.tau_a.reshape(tau.shape), tau, rtol=1e-12, atol=1e-12)


def test_the_derivatives_block_runs_after_the_api_tour():
    import numpy as np

    blocks = python_blocks(README)
    tour = blocks[0].replace("aggressive().sample(201)", "aggressive().sample(5)")
    scope = {"__name__": "readme"}
    exec(compile(tour, "README.md", "exec"), scope)
    traj = scope["traj"]
    scope.update(qa=traj.a, dqa=traj.da, ddqa=traj.dda, a=traj.a, da=traj.da, dda=traj.dda)
    exec(compile(blocks[3], "README.md", "exec"), scope)
    d, f = scope["d"], scope["f"]
    # the implicit-function identity, and the compiled derivatives against the generic ones
    identity = np.einsum("nij,njk->nik", f.dddqa_dtau, d.dtau_dddqa)
    np.testing.assert_allclose(identity, np.broadcast_to(np.eye(3), identity.shape), atol=1e-12)
    for compiled, generic in zip((scope["dtau_da"], scope["dtau_dda"], scope["dtau_ddda"]), d,
                                 strict=True):
        np.testing.assert_allclose(compiled, generic, rtol=1e-9, atol=1e-9)


def test_the_sweep_block_runs_as_a_script(tmp_path, monkeypatch):
    """Run as ``__main__`` (its guard), on the committed examples, from a scratch folder."""
    import shutil

    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    scope = {"__name__": "__main__"}
    exec(compile(python_blocks(README)[4], "README.md", "exec"), scope)
    assert len(scope["table"]) > 0 and len(scope["runs"]) > 0
    assert (tmp_path / "campaign-out" / "results.parquet").is_file()


def test_the_readme_gives_the_docs_build_command_and_ci_runs_it():
    command = 'pip install -e ".[docs]" && sphinx-build -W -b html docs docs/_build/html'
    assert command in [b.strip() for b in bash_blocks(README)]
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install -q -e ".[docs]"' in ci
    build = "sphinx-build -W -b html docs docs/_build/html"
    lines = [line.strip() for line in ci.splitlines()]
    assert build in lines
    # the README's test command runs first, in a venv that has nothing else (issue 29: it
    # must pass without the docs extra); the site tests run after the build, required
    test = lines.index('pip install -e ".[test]" && pytest')
    before = [line for line in lines[:test] if line.startswith(("pip ", "python -m pip"))]
    assert before == []
    assert test < lines.index('pip install -q -e ".[docs]"') < lines.index(build)
    assert lines.index(build) < lines.index("PSP3_REQUIRE_EXTRAS=docs pytest -p no:cacheprovider "
                                            "tests/docs")


def test_ci_also_tests_the_newest_release_of_every_dependency():
    lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    eager = ('pip install -q --no-cache-dir --upgrade --upgrade-strategy eager -e ".[test]"')
    assert eager in lines
    after = lines[lines.index(eager):]
    assert "pytest -p no:cacheprovider" in after
    printed = after[:after.index("pytest -p no:cacheprovider")]
    for name in ("pin", "numpy", "scipy", "mujoco", "numba"):
        assert any(f'"{name}"' in line for line in printed)


def test_the_first_screen_links_the_your_own_robot_page():
    first_screen = "\n".join(README.splitlines()[:25])
    assert "(docs/your-own-robot.md)" in first_screen
    assert (ROOT / "docs" / "your-own-robot.md").is_file()


def test_ci_asserts_that_every_install_built_the_compiled_kernel():
    # the build is optional (no compiler: the pure-Python package installs), so CI checks
    # that each of its installs did build noc._kernel, from outside the checkout (-P)
    lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    check = 'python -P -c "import noc._kernel"'
    for install in ('pip install -e ".[test]" && pytest',
                    'pip install -q --no-cache-dir --upgrade --upgrade-strategy eager '
                    '-e ".[test]"',
                    'pip install . && psp3 demo'):
        assert lines[lines.index(install) + 1].startswith(check), install
