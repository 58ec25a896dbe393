"""The example notebooks (docs/examples/*.py, jupytext percent scripts) run top to bottom on coarse settings,
and each renders to HTML with its outputs; an example that raises fails here with the cell that raised."""
import os
import sys

import pytest

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "docs", "examples")
sys.path.insert(0, EXAMPLES)
import render  # noqa: E402  (docs/examples/render.py)


@pytest.mark.parametrize("name", render.examples())
def test_the_example_runs_top_to_bottom(name, tmp_path, monkeypatch):
    from nbconvert import HTMLExporter

    monkeypatch.setenv("UCI_EXAMPLE_OUT", str(tmp_path))  # (restored after the test)
    nb = render.execute(name, str(tmp_path))
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
    body, _ = HTMLExporter().from_notebook_node(nb)
    assert "Traceback" not in body and sum(bool(c.get("outputs")) for c in nb.cells if c.cell_type == "code") >= 2


def test_there_are_the_five_documented_examples():
    assert render.examples() == ["01_partner_swap.py", "02_orientation_study.py", "03_dask_sweep.py", "04_tpa.py",
                                 "05_monte_carlo_and_robust_optimum.py"]
