"""The report as one self-contained HTML page: images as base64 data URIs, no scripts, no
external URLs, so it opens offline and can be mailed as one file.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

from validation.report.curves import SOURCES

_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:2em auto;max-width:1100px;
color:#222;line-height:1.45;padding:0 1em}
h1{font-size:1.6em;margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;
margin-top:2em}h3{margin-bottom:.3em}
table{border-collapse:collapse;margin:.6em 0;font-size:.88em}
td,th{border:1px solid #ccc;padding:.25em .55em;text-align:left;vertical-align:top}
th{background:#f3f3f3}td.num{text-align:right;font-variant-numeric:tabular-nums}
img{max-width:100%;height:auto;border:1px solid #ddd}
.missing{color:#a33}.note{color:#555;font-size:.9em}
.badge{display:inline-block;padding:.05em .5em;border-radius:.6em;background:#eef;font-size:.85em}
pre{background:#f7f7f7;padding:.6em;overflow-x:auto;font-size:.82em;white-space:pre-wrap}
figure{margin:1em 0}figcaption{font-size:.85em;color:#555}
"""


def data_uri(png: Path) -> str:
    """A PNG file as a ``data:image/png;base64,...`` URI."""
    return "data:image/png;base64," + base64.b64encode(Path(png).read_bytes()).decode("ascii")


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _num(value: Any, digits: int = 4) -> str:
    if value is None:
        return "&ndash;"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return _e(value)


def _signed(value: float) -> str:
    return f"{'+' if value >= 0 else '&minus;'} {abs(value):.5g}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(rows_cell for rows_cell in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _td(value: Any, num: bool = False) -> str:
    if value is None:
        return "<td>&ndash;</td>"
    return f'<td class="num">{_num(value)}</td>' if num else f"<td>{_e(value)}</td>"


def _image(png: Path | None, alt: str, caption: str = "") -> str:
    if png is None or not Path(png).is_file():
        return f'<p class="missing">{_e(alt)}: not available</p>'
    cap = f"<figcaption>{_e(caption)}</figcaption>" if caption else ""
    return f'<figure><img src="{data_uri(png)}" alt="{_e(alt)}">{cap}</figure>'


def _quantity(q: dict, png: Path | None) -> str:
    parts = [f'<h3 id="{_e(q["key"])}">{_e(q["title"])}</h3>', _image(png, q["title"])]
    for note in q["notes"]:
        parts.append(f'<p class="note">{_e(note)}</p>')
    for source, reason in q["missing"].items():
        parts.append(f'<p class="missing">{_e(SOURCES.get(source, source))}: not available: '
                     f"{_e(reason)}</p>")
    if q["claims"]:
        rows = [[_td(c["label"]), _td(c["series"]), _td(c["x"], True), _td(c["value"], True),
                 _td(c["provenance"])] for c in q["claims"]]
        parts.append("<p>Published claims:</p>"
                     + _table(["claim", "series", "x", "value", "provenance"], rows))
    if q["comparisons"]:
        rows = []
        for c in q["comparisons"]:
            rng = "&ndash;" if c["x_range"] is None else \
                f"{c['x_range'][0]:.4g} to {c['x_range'][1]:.4g}"
            rows.append([_td(c["series"]), _td(c["curve"]), _td(c["reference"]),
                         f'<td class="num">{rng}</td>', _td(c["rmse"], True),
                         _td(c["max_abs"], True), _td(c["percent_of_range"], True),
                         _td(c["points"], True), _td(c["note"])])
        parts.append(_table(["series", "curve", "against", f"valid range ({q['x_label']})",
                             "RMSE", "max |difference|", "% of range", "points", "note"], rows))
    rows = [[_td(c["label"]), _td(c["provenance"]),
             f'<td class="num">{c["valid_range"][0]:.4g} to {c["valid_range"][1]:.4g}</td>']
            for c in q["curves"]]
    if rows:
        parts.append("<details><summary>Curves and their provenance</summary>"
                     + _table(["curve", "provenance", "valid range"], rows) + "</details>")
    return "\n".join(parts)


def render_page(report: dict, figures: dict[str, Path | None], path: Path) -> Path:
    """Write ``report`` (the dict that also goes to report.json) as ``path`` (HTML)."""
    out: list[str] = [
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>pasoro report: model vs FEA vs experiment</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>pasoro report: model vs FEA vs experiment</h1>",
        f'<p class="note">Generated {_e(report["generated_utc"])} in {report["wall_s"]:.0f} s; '
        f'mode <span class="badge">{_e(report["mode"])}</span>. Units: pressure kPa, length '
        "mm, angle deg, force N.</p>",
        "<p>The multi-DOF parallel soft robot of <i>Modeling and Experimental Study of a Novel "
        "Multi-DOF Parallel Soft Robot</i> (IEEE Access 8, 2020), from four sources on common "
        "axes: the closed-form model under the paper's law and under a law fitted to the FEA, "
        "the FEA, and experiment (the paper's printed values and claims, and rig runs when a "
        "run database is given; without one a <b>simulated rig</b>, never called experiment).</p>",
    ]
    for line in report["mode_notes"]:
        out.append(f'<p class="note">{_e(line)}</p>')
    out.append("<h2>Sources</h2>")
    given = any(r.get("provenance") for r in report["fea"])  # a column for --fea-results
    rows = [[_td(r["name"]), _td(r["status"]), _td(r["origin"]), _td(r["reason"]),
             _td(r["case"]), *([_td(r.get("provenance") or "")] if given else []),
             _td(r["dofs"], True), _td(r["wall_s"], True)]
            for r in report["fea"]]
    out.append("<h3>FEA cases</h3>" + _table(
        ["case", "status", "origin", "reason", "case file",
         *(["given result (folder)"] if given else []), "DOFs", "wall s"], rows))
    for r in report["fea"]:
        if r.get("case_match") == "differs":  # --fea-results of another case text
            out.append(f'<p class="missing">{_e(r["name"])}: the given result in '
                       f'{_e(r["provenance"])} is not of the shipped case: '
                       f'{_e(r["case_check"])}</p>')
    law = report.get("fea_law")
    if law:
        out.append(
            f"<p>FEA-fitted law (<code>model.law.fit_law</code>, degree {law['degree']}): "
            f"dL = {law['c2']:.5g} P&sup2; {_signed(law['c1'])} P {_signed(law['c0'])} (mm, kPa), "
            f"R&sup2; = {law['r_squared']:.5f}, valid {law['valid_kpa'][0]:g} to "
            f"{law['valid_kpa'][1]:.4g} kPa; from {_e(law['source'])}.</p>")
    else:
        out.append(f'<p class="missing">FEA-fitted law: not available: '
                   f'{_e(report.get("fea_law_missing", ""))}</p>')
    rig = report["rig"]
    out.append(f"<h3>Rig</h3><p>{_e(rig['description'])}</p>")
    if rig["runs"]:
        rows = [[_td(r["run"]), _td(r["protocol"]), _td(r["exit_status"]), _td(r["points"], True),
                 _td(r["source"])] for r in rig["runs"]]
        out.append(_table(["run", "protocol", "exit status", "points", "source"], rows))
    links = " &middot; ".join(f'<a href="#{_e(q["key"])}">{_e(q["title"])}</a>'
                              for q in report["quantities"])
    out.append(f"<h2>Quantities</h2><p class=\"note\">{links}</p>")
    for q in report["quantities"]:
        out.append(_quantity(q, figures.get(q["key"])))
    out.append("<h2>Shapes</h2>")
    for r in report["renders"]:
        if r["png"]:
            out.append(_image(Path(r["png"]), r["title"], r["caption"]))
        else:
            out.append(f'<p class="missing">{_e(r["title"])}: not available: '
                       f'{_e(r["reason"])}</p>')
    out.append("<h2>Assumptions and the paper's deviations</h2>")
    for item in report["assumptions"]:
        out.append(f"<h3>{_e(item['title'])}</h3><pre>{_e(item['text'])}</pre>")
    out.append("<h2>Reproduce</h2><h3>Commands</h3><pre>"
               + _e("\n".join(report["commands"])) + "</pre>")
    rows = [[_td(c["name"]), _td(c["case"]), _td(c["case_sha256"])]
            for c in report["fea"] if c.get("case_sha256")]
    out.append("<h3>Case files (sha256)</h3>" + _table(["case", "file", "sha256"], rows))
    rows = [[_td(k), _td(v)] for k, v in report["versions"].items()]
    out.append("<h3>Package versions</h3>" + _table(["package", "version"], rows))
    out.append("</body></html>")
    path.write_text("\n".join(out), encoding="utf-8")
    return path
