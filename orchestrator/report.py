"""``uci report OUTDIR``: one self-contained HTML page of an output folder — the system view, interactive plots
of its spectra (zoom, hover with units), its key tables, its figures and its provenance. The page carries
plotly.js and every image inline, so it opens offline and can be mailed as one file.

What the page shows is read from the folder's files, whatever command wrote them: ``scene.json`` (``uci
show``) as the 3D view; ``power*.csv`` (W per frequency line) and ``spl.csv`` (dB) as interactive plots;
every CSV of at most :data:`TABLE_ROWS` rows (path shares, orientation summaries, rankings, band errors) as
a table; every PNG; ``provenance.json`` as the command, the package versions and the SHA-256 of every input.
"""
from __future__ import annotations

import base64
import csv
import html
import json
import os

import numpy as np

from components.errors import InputError
from components.formats.atomic import atomic_path

from . import provenance
from .io import final_path
from .scene import scene_figure

FILE = "report.html"
TABLE_ROWS = 200  # a CSV of at most this many rows is shown as a table (longer ones are data, not tables)
MAX_CSV_BYTES = 64 * 2**20  # a CSV larger than this is not read for the page


def _read_csv(path: str):
    """(header, rows) of a CSV file, (None, None) for a large or empty one; an unreadable one is refused."""
    if os.path.getsize(path) > MAX_CSV_BYTES:
        return None, None
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path}: not a CSV table ({exc})") from None
    return (rows[0], rows[1:]) if rows and rows[0] else (None, None)


def _read_json(path: str) -> dict:
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{path}: not a JSON file ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: not a JSON object")
    return data


def _table(header, rows) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(v)}</td>" for v in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _spectrum_figure(name: str, header, rows, unit: str, log: bool):
    import plotly.graph_objects as go

    data = np.array(rows, float)
    fig = go.Figure()
    for k, col in enumerate(header[1:], start=1):
        y = data[:, k]
        fig.add_trace(go.Scatter(x=data[:, 0].tolist(), y=(np.abs(y) if log else y).tolist(), mode="lines", name=col,
                                 hovertemplate=f"{col}<br>%{{x:g}} Hz<br>%{{y:.4g}} {unit}<extra></extra>"))
    fig.update_layout(title=name, xaxis_title="frequency [Hz]", height=480, yaxis_type="log" if log else "linear",
                      yaxis_title=f"[{unit}]" + (" (magnitude)" if log else ""))
    return fig


def write_report(folder: str) -> str:
    """``folder/report.html`` from the files in ``folder``; returns its file name. A folder that does not
    exist, or holds none of the files a report shows, is refused naming it."""
    from plotly.offline import get_plotlyjs

    if not os.path.isdir(folder):
        raise InputError(f"{folder}: no such output folder")
    where = final_path(os.path.abspath(folder))  # (a command's staging folder: where it is published)
    names = sorted(os.listdir(folder))
    sections, figures = [], []
    scene_path = os.path.join(folder, "scene.json")
    if os.path.isfile(scene_path):
        try:
            figures.append(("system as placed", scene_figure(_read_json(scene_path))))
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise InputError(f"{scene_path}: not a scene of uci show ({type(exc).__name__}: {exc})") from None
    tables = []
    for n in names:
        if not n.endswith(".csv"):
            continue
        header, rows = _read_csv(os.path.join(folder, n))
        if header is None:
            continue
        if (n.startswith("power") or n == "spl.csv") and header[0] == "frequency_hz" and rows:
            try:
                figures.append((n, _spectrum_figure(n, header, rows, "W" if n.startswith("power") else "dB",
                                                    n.startswith("power"))))
            except ValueError:
                pass  # not numeric: shown as a table if short
        if len(rows) <= TABLE_ROWS:
            tables.append((n, header, rows))
    images = [n for n in names if n.endswith(".png")]
    if not (figures or tables or images):
        raise InputError(f"{folder}: no result files to report (scene.json, CSV tables or spectra, PNG figures)")
    for title, fig in figures:
        sections.append(f"<h2>{html.escape(title)}</h2>" + fig.to_html(full_html=False, include_plotlyjs=False))
    for n, header, rows in tables:
        sections.append(f"<h2>{html.escape(n)}</h2>" + _table(header, rows))
    for n in images:
        with open(os.path.join(folder, n), "rb") as fh:
            data = base64.b64encode(fh.read()).decode("ascii")
        sections.append(f'<h2>{html.escape(n)}</h2><img alt="{html.escape(n)}" src="data:image/png;base64,{data}">')
    sections.append(_provenance(folder))
    page = (f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>uci report: {html.escape(where)}</title>"
            f"<style>{STYLE}</style><script>{get_plotlyjs()}</script></head><body>"
            f"<h1>{html.escape(os.path.basename(where))}</h1>"
            f"<p>{len(figures)} interactive plots, {len(tables)} tables, {len(images)} figures from "
            f"<code>{html.escape(where)}</code>.</p>" + "".join(sections) + "</body></html>")
    with atomic_path(os.path.join(folder, FILE)) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(page)
    return FILE


def _provenance(folder: str) -> str:
    path = os.path.join(folder, provenance.FILE)
    if not os.path.isfile(path):
        own = provenance.versions()
        return ("<h2>provenance</h2><p>This folder has no provenance.json (the command that wrote it did not record "
                "one). The report was made with:</p>" + _table(["package", "version"], list(own.items())))
    rec = _read_json(path)
    command = " ".join(str(a) for a in rec.get("command", []))
    return ("<h2>provenance</h2>" + f"<p>command: <code>{html.escape(command)}</code></p>"
            + _table(["package", "version"], [[str(k), str(v)] for k, v in rec.get("versions", {}).items()])
            + _table(["input", "SHA-256"], [[str(k), str(v)] for k, v in rec.get("inputs", {}).items()]))


STYLE = ("body{font-family:sans-serif;margin:2em;max-width:1200px} table{border-collapse:collapse;margin:0.5em 0 1.5em}"
         " td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px;text-align:right} th{background:#eee}"
         " img{max-width:100%} code{font-size:12px}")


def report_folder(folder: str) -> list[str]:
    """``uci report``: :func:`write_report`, and the line that says where it is."""
    return [f"wrote {os.path.join(folder, write_report(folder))}"]


def finish(out: str, report: bool, inputs=()) -> list[str]:
    """What every command writes last into its output folder: ``provenance.json`` (the command, the
    versions, the SHA-256 of ``inputs``) and, with ``report``, ``report.html``; returns their names."""
    files = [provenance.write(out, inputs)]
    if report:
        files.append(write_report(out))
    return files
