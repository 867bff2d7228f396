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
