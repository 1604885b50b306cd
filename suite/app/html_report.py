"""results/index.html (`bodyschema report`): one page over every protocol's run in a folder, with
its figures, thesis reference, claims and verdicts (readings side by side), the measured values
rounded, a link to its recording and the command that views it, and filters by chapter and
verdict in plain JavaScript. The page has no external resource; figures are linked relative to
the folder it is written in, like GALLERY.md."""
from __future__ import annotations

import csv
import html
import json
import math
import re
from pathlib import Path

import protocols

from ..names import display_names
from ..outputs import VERDICTS, cannot_fail, counts_text, verdict_of

SIGNIFICANT = 3     # digits a measured value is shown with


def chapter_of(thesis_ref: str) -> str:
    """'6' for 'Fig. 6.3a, section 6.1.2', 'beyond the thesis' for the comparisons."""
    m = re.match(r"\s*(?:Fig\.|Table)\s*(\d+)\.", thesis_ref)
    return m.group(1) if m else "beyond the thesis"


def rounded(v) -> str:
    """A number with SIGNIFICANT digits (integers as they are)."""
    if isinstance(v, bool) or v is None:
        return {True: "yes", False: "no", None: "–"}[v]
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        return f"{v:.{SIGNIFICANT}g}"
    return str(v)


class _Names:
    """Learner specs inside measured values (dict keys such as 'mean_<spec>') shown by their
    display names, the spec in a tooltip."""

    def __init__(self, names: dict[str, str]):
        self.names = names
        self.longest_first = sorted(names, key=len, reverse=True)

    def text(self, text: str) -> str:
        for spec in self.longest_first:
            if spec in text and self.names[spec] != spec:
                head, _, tail = text.partition(spec)
                return (html.escape(head) + f'<span class="spec" title="{html.escape(spec)}">'
                        f"{html.escape(self.names[spec])}</span>" + self.text(tail))
        return html.escape(text)

    def value(self, v, depth: int = 0) -> str:
        if isinstance(v, dict):
            items = [f"{self.text(str(k))}: {self.value(x, depth + 1)}" for k, x in v.items()]
            inner = ", ".join(items)
            return f"({inner})" if depth else inner
        if isinstance(v, list):
            sep = "; " if depth == 0 else ", "
            return ("" if depth == 0 else "[") + sep.join(
                self.value(x, depth + 1) for x in v) + ("" if depth == 0 else "]")
        if isinstance(v, str):
            return self.text(v)
        return html.escape(rounded(v))


def _learners_of(folder: Path, proto, claims) -> list[str]:
    specs = list(proto.learners) + [c.get("learner", "") for c in claims]
    table = folder / "results.csv"
    if table.is_file():
        with table.open(newline="") as fh:
            reader = csv.DictReader(fh)
            if reader.fieldnames and "learner" in reader.fieldnames:
                specs += [row["learner"] for row in reader]
    return [s for s in dict.fromkeys(specs) if s and s != "all"]


def _claims_rows(claims, names: _Names) -> tuple[list[str], list[str]]:
    """The header and the rows of a protocol's claims table: one row per claim and learner, one
    column per reading (verdict and measured value side by side)."""
    readings = list(dict.fromkeys(c.get("reading", "primary") for c in claims))
    rows: dict = {}
    for c in claims:
        rows.setdefault((c["id"], c["learner"]), {})[c.get("reading", "primary")] = c
    head = ("<tr><th>claim</th><th>learner</th>"
            + "".join(f"<th>{html.escape(r)}</th>" for r in readings) + "</tr>")
    out = []
    for (cid, learner), by in rows.items():
        first = next(iter(by.values()))
        verdicts = sorted({verdict_of(c) for c in by.values()})
        criterion = html.escape(first.get("criterion", ""))
        if first.get("threshold_source"):
            criterion += f" (threshold: {html.escape(first['threshold_source'])})"
        fixed = cannot_fail(first)
        cells = []
        for r in readings:
            if r not in by:
                cells.append("<td>–</td>")
                continue
            c = by[r]
            v = verdict_of(c)
            note = (f'<div class="note">{html.escape(c["note"])}</div>'
                    if c.get("note") and r != "primary" else "")
            cells.append(f'<td class="reading"><span class="verdict v-{v.replace(" ", "-")}">'
                         f"{html.escape(v)}</span>"
                         f'<div class="measured">{names.value(c.get("measured"))}</div>{note}</td>')
        learner_cell = (names.text(learner) if learner != "all" else "all")
        out.append(
            f'<tr class="claim" data-verdicts="{html.escape("|".join(verdicts))}">'
            f'<td><b>{html.escape(cid)}</b><div class="thesis">{html.escape(first.get("thesis", ""))}'
            f'</div><div class="criterion">{criterion}</div>'
            + (f'<div class="fixed">cannot fail, {html.escape(fixed)}</div>' if fixed else "")
            + f"</td><td>{learner_cell}</td>" + "".join(cells) + "</tr>")
    return [head], out


def _view_command(pid: str, out_dir: Path) -> str:
    cmd = f"bodyschema view {pid} --web"
    return cmd if out_dir.name == "results" else cmd + f" --out {out_dir}"


def _section(pid: str, proto, out_dir: Path) -> tuple[str, str, set]:
    folder = out_dir / pid
    chapter = chapter_of(proto.thesis_ref)
    path = folder / "claims.json"
    claims, scale = [], "not run"
    if path.is_file():
        try:
            data = json.loads(path.read_text())
            claims, scale = list(data["claims"]), str(data.get("scale", "?"))
        except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
            scale = "unreadable claims.json"
    names = _Names(display_names(_learners_of(folder, proto, claims)))
    pngs = sorted(folder.glob("*.png"), key=lambda p: (p.name != "figure.png", p.name))
    figures = "".join(
        f'<a href="{html.escape(pid)}/{html.escape(p.name)}"><img class="figure" loading="lazy" '
        f'src="{html.escape(pid)}/{html.escape(p.name)}" alt="{html.escape(pid)} {html.escape(p.stem)}">'
        "</a>" for p in pngs)
    rrd = folder / "recording.rrd"
    recording = (f'<a href="{html.escape(pid)}/recording.rrd">recording.rrd</a>' if rrd.is_file()
                 else "recording.rrd (not committed: recordings are written by the run)")
    verdicts = {verdict_of(c) for c in claims}
    head, rows = _claims_rows(claims, names) if claims else ([], [])
    table = (f'<table class="claims">{"".join(head)}{"".join(rows)}</table>' if rows
             else "<p><i>no claims</i></p>")
    counts = counts_text(claims) if claims else "–"
    section = f"""
<section class="protocol" id="{html.escape(pid)}" data-chapter="{html.escape(chapter)}"
 data-verdicts="{html.escape('|'.join(sorted(verdicts)))}">
<h2>{html.escape(pid)}: {html.escape(proto.title)}</h2>
<p class="ref">{html.escape(proto.thesis_ref)} · scale <code>{html.escape(scale)}</code> ·
claims reproduced <b>{html.escape(counts)}</b> ·
<a href="{html.escape(pid)}/summary.md">summary</a></p>
<p class="description">{html.escape(proto.description)}</p>
<div class="figures">{figures or '<i>no figure</i>'}</div>
{table}
<p class="recording">Recording: {recording}; view it with <code>{html.escape(_view_command(pid, out_dir))}</code></p>
</section>"""
    row = (f'<tr class="index" data-chapter="{html.escape(chapter)}" '
           f'data-verdicts="{html.escape("|".join(sorted(verdicts)))}"><td><a href="#{html.escape(pid)}">'
           f"{html.escape(pid)}</a></td><td>{html.escape(proto.thesis_ref)}</td><td>{html.escape(scale)}"
           f"</td><td>{html.escape(counts)}</td></tr>")
    return section, row, {chapter}


STYLE = """
body{font-family:system-ui,sans-serif;margin:1.5em;max-width:1200px;color:#222}
h2{margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.5em 0;font-size:.9em}
td,th{border:1px solid #ddd;padding:.3em .5em;vertical-align:top;text-align:left}
.figure{max-width:100%;margin:.3em 0;border:1px solid #eee}
.thesis{font-style:italic;color:#555}.criterion,.note,.fixed{color:#666;font-size:.9em}
.measured{font-family:ui-monospace,monospace;font-size:.85em;max-width:32em;overflow-wrap:anywhere}
.verdict{font-weight:bold;padding:0 .3em;border-radius:3px}
.v-holds{background:#d7f5d7}.v-does-not{background:#f8d0d0}
.v-not-evaluable{background:#eee}.v-diverged{background:#f8e0b0}
.spec{border-bottom:1px dotted #888;cursor:help}
#filters{position:sticky;top:0;background:#fff;padding:.5em 0;border-bottom:1px solid #ccc}
.hidden{display:none}
"""

SCRIPT = """
(function(){
  function checked(name){
    return Array.from(document.querySelectorAll('input[name="'+name+'"]:checked')).map(function(e){return e.value;});
  }
  function apply(){
    var chapters = checked('chapter'), verdicts = checked('verdict');
    var shown = 0;
    document.querySelectorAll('section.protocol').forEach(function(sec){
      var rows = sec.querySelectorAll('tr.claim'), any = rows.length === 0;
      rows.forEach(function(tr){
        var ok = tr.dataset.verdicts.split('|').some(function(v){return verdicts.indexOf(v) >= 0;});
        tr.classList.toggle('hidden', !ok);
        if (ok) any = true;
      });
      var visible = chapters.indexOf(sec.dataset.chapter) >= 0 && any;
      sec.classList.toggle('hidden', !visible);
      var idx = document.querySelector('tr.index td a[href="#'+sec.id+'"]');
      if (idx) idx.closest('tr').classList.toggle('hidden', !visible);
      if (visible) shown += 1;
    });
    document.getElementById('shown').textContent = shown;
  }
  document.querySelectorAll('#filters input').forEach(function(e){e.addEventListener('change', apply);});
  apply();
})();
"""


def html_report(out_dir) -> str:
    """The page over every protocol under out_dir, as a string (the caller writes it)."""
    out_dir = Path(out_dir)
    sections, rows, chapters = [], [], []
    for pid, proto in protocols.available().items():
        section, row, chapter = _section(pid, proto, out_dir)
        sections.append(section)
        rows.append(row)
        chapters += [c for c in chapter if c not in chapters]
    chapters.sort(key=lambda c: (not c.isdigit(), int(c) if c.isdigit() else 0, c))
    chapter_boxes = " ".join(
        f'<label><input type="checkbox" name="chapter" value="{html.escape(c)}" checked> '
        f"{'chapter ' + c if c.isdigit() else html.escape(c)}</label>" for c in chapters)
    verdict_boxes = " ".join(
        f'<label><input type="checkbox" name="verdict" value="{v}" checked> {v}</label>'
        for v in VERDICTS)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>bodyschema-suite: reproduction of the thesis's figures and claims</title>
<link rel="icon" href="data:,">
<style>{STYLE}</style></head><body>
<h1>Reproduction of the thesis's figures and claims</h1>
<p>Generated by <code>bodyschema report</code> from the figures and <code>claims.json</code> of each
run in this folder. Claims reproduced: the primary readings that can fail, then the labelled
variants, then apart the claims that cannot fail, and the diverged readings. Learner names are
shortened; hover over one for its full spec.</p>
<div id="filters"><b>Chapter:</b> {chapter_boxes}<br><b>Verdict:</b> {verdict_boxes}
· <span id="shown">{len(sections)}</span> protocols shown</div>
<table class="index"><tr><th>protocol</th><th>thesis</th><th>scale</th><th>claims reproduced</th></tr>
{"".join(rows)}</table>
{"".join(sections)}
<script>{SCRIPT}</script>
</body></html>
"""
