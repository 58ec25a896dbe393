"""``uci report`` and ``--report``: one self-contained page per output folder, checked in a real browser
(headless Chromium: it loads, draws something and raises no JavaScript error), with the numbers of the
folder's files, its provenance, and bad input refused with nothing written."""
import csv
import hashlib
import json
import re

import numpy as np
import pytest

import browser
from orchestrator.cli import main

from suspension_rig import COARSE


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    system = d / "coarse.toml"
    system.write_text(COARSE.format(start=1.0))
    out = d / "run"
    assert main(["run", str(system), "--out", str(out), "--report", "--no-progress"]) == 0
    return system, out


def _traces(page: str, title: str) -> list[dict]:
    """The plotly traces of the figure under the heading ``title``."""
    section = page.split(f"<h2>{title}</h2>", 1)[1].split("<h2>", 1)[0]
    start = section.index("Plotly.newPlot(")
    args = section[start + len("Plotly.newPlot("):]
    args = args[args.index(",") + 1:].lstrip()
    return json.JSONDecoder().raw_decode(args)[0]


def test_the_run_report_carries_the_runs_numbers_and_its_provenance(run_folder):
    system, out = run_folder
    page = (out / "report.html").read_text()
    assert 'src="http' not in page and "<h1>run</h1>" in page  # offline; named after the folder, not a stage
    rows = list(csv.reader(open(out / "power.csv")))
    data = np.array(rows[1:], float)
    traces = {t["name"]: t for t in _traces(page, "power.csv")}
    assert list(traces) == rows[0][1:]
    assert np.array_equal(traces["power_total_w"]["x"], data[:, 0])
    assert np.array_equal(traces["power_total_w"]["y"], np.abs(data[:, 1]))
    shares = list(csv.reader(open(out / "path_share.csv")))
    table = page.split("<h2>path_share.csv</h2>", 1)[1].split("</table>", 1)[0]
    cells = re.findall(r"<t[dh]>([^<]*)</t[dh]>", table)
    assert cells == [c for r in shares for c in r]  # every cell of path_share.csv, in order
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["command"][:2] == ["uci", "run"]
    assert prov["inputs"][str(system)] == hashlib.sha256(system.read_bytes()).hexdigest()
    assert hashlib.sha256(system.read_bytes()).hexdigest() in page and "numpy" in page


@pytest.mark.skipif(browser.chromium() is None, reason="headless Chromium not installed (Debian: apt-get install chromium)")
def test_the_report_opens_in_a_real_browser_without_errors(run_folder, tmp_path):
    """Chromium loads the report (and the 3D view of uci show), draws a page that is not blank, and its
    JavaScript raises no error."""
    import io

    from PIL import Image

    system, out = run_folder
    assert main(["show", str(system), "--out", str(tmp_path / "view"), "--no-progress"]) == 0
    assert main(["report", str(tmp_path / "view")]) == 0
    for page in (out / "report.html", tmp_path / "view" / "report.html"):
        png, errors = browser.load(page)
        assert errors == [], (page, errors)
        img = np.asarray(Image.open(io.BytesIO(png)).convert("L"), float)
        assert img.shape[0] > 500 and img.std() > 10, page  # something drawn, not a blank page
        assert len(np.unique(img)) > 50, page
    # the browser check can fail: a page with a script error is caught
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>undefinedFunction()</script></body></html>")
    assert any("undefinedFunction" in e for e in browser.load(bad)[1])


def test_bad_report_requests_are_refused_with_nothing_written(tmp_path, capsys):
    assert main(["report", str(tmp_path / "none")]) == 2
    assert "none: no such output folder" in capsys.readouterr().err and not (tmp_path / "none").exists()
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("x")
    assert main(["report", str(tmp_path / "empty")]) == 2
    assert "no result files" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "empty").iterdir()) == ["notes.txt"]
    for name, data, message in (("scene.json", b"{not json", "scene.json: not a JSON file"),
                                ("scene.json", b"[1, 2]", "scene.json: not a JSON object"),
                                ("scene.json", b'{"components": 3}', "scene.json: not a scene of uci show"),
                                ("power.csv", b"\xff\xfe\x00bad", "power.csv: not a CSV table")):
        d = tmp_path / f"bad_{name}_{len(data)}"
        d.mkdir()
        (d / name).write_bytes(data)
        assert main(["report", str(d)]) == 2, name
        assert message in capsys.readouterr().err and not (d / "report.html").exists()


def test_studies_write_their_report_and_provenance(run_folder, tmp_path):
    """--report on a study (a sweep here; orientation-study, rim-study and cms-study take it too)."""
    system, _ = run_folder
    out = tmp_path / "sweep"
    assert main(["sweep", str(system), "--vary", "bushing1.angle_z=0:30:30", "--out", str(out), "--report",
                 "--no-progress"]) == 0
    page = (out / "report.html").read_text()
    assert "<h2>sweep.png</h2>" in page and "<h2>provenance</h2>" in page and 'src="http' not in page
    assert json.loads((out / "provenance.json").read_text())["command"][:2] == ["uci", "sweep"]
