"""The "Your own robot" page (docs/your-own-robot.md) runs, and what it shows holds.

Its code cells (the ``noc`` commands among them) are executed at build time by myst-nb; here
they run without a build, in order, as the page runs them, so that the README's test command
checks the page too. Then its claims are checked by other routes: the forces the command wrote
against ``noc.inverse_dynamics`` and the MJCF, its constraintDynamics check against a planted
wrong force, and its table of closure kinds against the loader.
"""

import re
from pathlib import Path

import numpy as np
import pytest

import noc

DOCS = Path(__file__).parents[2] / "docs"
PAGE = DOCS / "your-own-robot.md"
FIVEBAR = DOCS.parent / "robots" / "fivebar"


def code_cells(text: str) -> list[str]:
    """The Python source of each ``{code-cell}`` of a MyST page, its options taken out."""
    cells = re.findall(r"```\{code-cell\} python\n(.*?)```", text, flags=re.S)
    return ["\n".join(line for line in cell.splitlines() if not re.match(r":\w+:", line))
            for cell in cells]


@pytest.fixture(scope="module")
def page():
    """The page's namespace after all its cells ran (from docs/, as the build runs them), with
    what it printed; the scratch folder is kept until the tests are done."""
    import contextlib
    import io
    import os
    import shutil

    cells = code_cells(PAGE.read_text())
    scope = {"__name__": "your_own_robot"}
    out = io.StringIO()
    here = os.getcwd()
    os.chdir(DOCS)
    try:
        with contextlib.redirect_stdout(out):
            for i, cell in enumerate(cells[:-1]):  # the last one removes the scratch folder
                exec(compile(cell, f"{PAGE.name}, cell {i + 1}", "exec"), scope)
        scope["printed"] = out.getvalue()
        yield scope
    finally:
        os.chdir(here)
        shutil.rmtree(scope.get("_WORK", ""), ignore_errors=True)


def test_the_page_is_in_the_guide_and_shows_the_files_in_full():
    assert "your-own-robot" in (DOCS / "index.md").read_text()
    text = PAGE.read_text()
    for name in ("fivebar.urdf", "fivebar.yaml", "fivebar.xml"):
        assert f"```{{literalinclude}} ../robots/fivebar/{name}\n" in text
        assert (FIVEBAR / name).is_file()


def test_every_command_of_the_page_ran_and_printed_its_output(page):
    printed = page["printed"]
    cells = "\n".join(code_cells(PAGE.read_text()))
    commands = re.findall(r'shell\("(.*?)"(?:\s*"(.*?)")?\)', cells, flags=re.S)
    assert len(commands) == cells.count("shell(\"") >= 6
    for first, rest in commands:
        assert f"$ {first}{rest}" in printed
    # the modes table: the two modes of the five-bar at the motors' zero, the reference's first
    assert "assembly modes at qa = (0, 0): 2 found from 64 starts" in printed
    assert "assembly mode - (the reference pose's) at the first sample (t = 0 s)" in printed
    assert printed.count("degrees of freedom at the reference pose: 2 (nv 4 - rank 2 of the 3 "
                         "closure rows)") == 2
    assert printed.count("1  point  tip1 -- tip2: 3 rows, rank 2") == 2
    assert "wrote forces.csv" in printed and "wrote forces-mjcf.csv" in printed
    assert "(the reference pose's) at the first sample (t = 0 s): elbow1 = " in printed
    assert "wrote fivebar-cli.html (" in printed


def test_the_commands_forces_are_the_noc_forces_and_pass_constraint_dynamics(page):
    chain = noc.chain_from_urdf(FIVEBAR / "fivebar.urdf", closures=FIVEBAR / "fivebar.yaml")
    reference = noc.inverse_dynamics(chain, page["theta"], page["dtheta"], page["ddtheta"])
    assert np.abs(page["tau"] - reference).max() <= 1e-12 * np.abs(reference).max()
    assert np.abs(page["from_mjcf"] - reference).max() <= 1e-12 * np.abs(reference).max()
    assert page["check"].ok(1e-9)
    # the page's check fails on torques 1e-6 N m off
    wrong = noc.check_constraint_dynamics(chain, page["theta"], page["dtheta"], page["ddtheta"],
                                          tau_a=page["tau"] + 1e-6)
    assert not wrong.ok(1e-9)


def test_the_viewer_pages_were_written(page):
    html = page["page"]
    assert html.name == "fivebar.html" and html.stat().st_size > 10_000
    assert "My five-bar" in html.read_text()
    cli_page = html.with_name("fivebar-cli.html").read_text()
    assert len(cli_page) > 10_000 and "<script src" not in cli_page


@pytest.mark.parametrize("yaml_type, kind", [("3d", "point"), ("3D", "point"), ("6d", "frame"),
                                             ("6D", "frame")])
def test_the_tables_closure_kinds_are_the_loaders(tmp_path, yaml_type, kind):
    path = tmp_path / "robot.yaml"
    path.write_text(f"closed_loop: [[tip1, tip2]]\ntype: ['{yaml_type}']\n"
                    "name_mot: [theta1, theta2]\n")
    closures = noc.loaders.read_closure_file(path).closures
    assert [(c.frame1, c.frame2, c.kind) for c in closures] == [("tip1", "tip2", kind)]
    row = f"| `{yaml_type[0]}d` (or `{yaml_type[0]}D`) | `\"{kind}\"` |"
    assert row in PAGE.read_text()
