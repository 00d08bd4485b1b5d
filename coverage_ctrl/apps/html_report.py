"""One self-contained HTML report of where a controller stands.

:func:`write_report` reads whatever files exist in the report folders (``paper``: the figures of
``coverage-ctrl reproduce paper`` and its ``provenance.json``, shown first; ``verify``:
``summary.csv``, ``mutants.csv``, ``scenarios.csv``, ``claims.md``, ``provenance.json``;
``bench``: ``quality.csv``, ``speed.csv``, every ``*.png``; any other ``*.csv`` or ``*.png``
there too) and writes one HTML file: the verdict, the claims ledger with its evidence,
the property table with counterexamples, the mutants, the scenario suite, the quality and
speed tables, the figures (embedded as base64 PNG, so the file needs no network and no
other file to be viewed) and the provenance (version, git revision when available,
profile, seed policy, time; per file, the commit that last changed a tracked file or the run
its folder's ``provenance.json`` records, never a file's mtime, which on a fresh clone is the
clone's time). Each expected file that is missing is named, with the
command that produces it; a table gaining columns is shown with all of them.

Every section has a stable ``id`` (``verdict``, ``paper``, ``claims``, ``properties``, ``mutants``,
``scenarios``, ``quality``, ``speed``, ``figures``, ``provenance``) and every table a
``data-table`` attribute naming its file, for tests and for readers who link to it.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import os
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._common.atomic import write_text
from .._common.version import __version__
from ..analysis.verdicts import Verdict
from ..simulation.run import StatusCode
from .figures import PAPER_FIGURES

__all__ = ["EXPECTED", "ReportInputs", "derive_verdict", "git_revision", "markdown_to_html", "render_report",
           "write_provenance", "write_report"]

#: The files the report looks for: (folder, file, section id, title, produced by).
EXPECTED: tuple[tuple[str, str, str, str, str], ...] = (
    ("verify", "claims.md", "claims", "Claims ledger", "coverage-ctrl verify"),
    ("verify", "summary.csv", "properties", "Properties (with minimal counterexamples)", "coverage-ctrl verify"),
    ("verify", "mutants.csv", "mutants", "Mutants", "coverage-ctrl verify"),
    ("verify", "scenarios.csv", "scenarios", "Scenario suite", "coverage-ctrl verify"),
    ("bench", "quality.csv", "quality", "Quality", "nox -s bench (benchmarks/quality.py)"),
    ("bench", "speed.csv", "speed", "Speed", "nox -s bench (benchmarks/run.py)"),
)
#: Rows shown per table (the rest are counted, and are in the CSV).
MAX_ROWS = 400

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:2em auto;max-width:1400px;padding:0 1em;
color:#1b1b1b;line-height:1.4}
h1{margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
.verdict{display:inline-block;font-size:1.6em;font-weight:bold;padding:.3em .8em;border-radius:.3em;color:#fff}
.PASS{background:#1a7f37}.FAIL{background:#cf222e}.ERROR{background:#9a6700}.UNKNOWN{background:#57606a}
.INCONCLUSIVE{background:#57606a}
.missing{background:#fff8c5;border-left:4px solid #d4a72c;padding:.4em .8em}
.tablewrap{overflow-x:auto;max-height:36em;overflow-y:auto;border:1px solid #ddd}
table{border-collapse:collapse;font-size:.85em}th,td{border:1px solid #ddd;padding:.25em .5em;vertical-align:top;
text-align:left}th{background:#f6f8fa;position:sticky;top:0}td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.bad td{background:#ffebe9}figure{display:inline-block;margin:1em;max-width:100%}figure img{max-width:100%;
border:1px solid #ddd}figcaption{font-size:.85em;color:#555}code{background:#f6f8fa;padding:0 .2em}
.note{color:#555;font-size:.9em}
"""


@dataclass(frozen=True)
class ReportInputs:
    """The folders the report reads (any may be missing): the gate's, the benchmarks' and the paper
    reproduction's (``coverage-ctrl reproduce paper``, whose figures come first).

    Examples
    --------
    >>> inputs = ReportInputs(Path("reports/verify"), Path("reports/bench"))
    >>> inputs.folder("verify").name, inputs.folder("bench").name, str(inputs.folder("paper"))
    ('verify', 'bench', 'reports/paper')
    """

    verify: Path
    bench: Path
    paper: Path | None = None  # default: the verify folder's sibling "paper", as reports/verify and reports/paper
    compare: Path | None = None  # default: the verify folder's sibling "compare" (coverage-ctrl compare --out)

    def __post_init__(self) -> None:
        if self.paper is None:
            object.__setattr__(self, "paper", Path(self.verify).parent / "paper")
        if self.compare is None:
            object.__setattr__(self, "compare", Path(self.verify).parent / "compare")

    def folder(self, key: str) -> Path:
        return {"verify": self.verify, "bench": self.bench, "paper": self.paper, "compare": self.compare}[key]


def git_revision(cwd: str | os.PathLike[str] | None = None) -> str | None:
    """``git describe --always --dirty`` of ``cwd`` (default: the package's folder), or None.

    Examples
    --------
    Outside a git repository there is no revision:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     print(git_revision(d))
    None
    >>> rev = git_revision()
    >>> rev is None or isinstance(rev, str)
    True
    """
    where = Path(cwd) if cwd is not None else Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=12"], cwd=where,
                             capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def write_provenance(folder: str | os.PathLike[str], **fields: Any) -> Path:
    """Write ``folder/provenance.json``: version, git revision, UTC time and ``fields`` (atomically).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = write_provenance(d, profile="ci", seed=3)
    ...     rec = json.loads(path.read_text())
    >>> path.name, rec["profile"], rec["seed"], sorted(rec)
    ('provenance.json', 'ci', 3, ['coverage_ctrl_version', 'git_revision', 'profile', 'seed', 'time_utc'])
    """

    rec = {"coverage_ctrl_version": __version__, "git_revision": git_revision(),
           "time_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"), **fields}
    return write_text(Path(folder) / "provenance.json", json.dumps(rec, indent=2, sort_keys=True, default=str))


def _read_csv(path: Path) -> tuple[Any, str | None]:
    import pandas as pd

    try:
        return pd.read_csv(path, keep_default_na=False, na_values=[""]), None
    except Exception as exc:  # an unreadable or empty file is reported in the page, not fatal
        return None, f"{type(exc).__name__}: {exc}"


def _text(col: Any) -> Any:
    """A column as strings, empty where the CSV cell was empty (pandas reads an all-empty column as floats)."""
    return col.astype(object).where(col.notna(), "").astype(str)


def _truthy(v: Any) -> bool:
    return str(v).strip().lower() in ("true", "1", "yes")


def derive_verdict(inputs: ReportInputs) -> tuple[Verdict, list[str]]:
    """The gate's verdict read back from ``verify/*.csv``; returns ``(verdict, reasons)``.

    ``verify/provenance.json`` wins when it records a ``verdict`` (the run's own). Otherwise:
    FAIL when a gating controller has a violation (``summary.csv``), a mutant was not
    caught (``mutants.csv``) or a gating controller's scenario has violations
    (``scenarios.csv``); UNKNOWN when ``summary.csv`` is missing or lacks the columns
    needed; PASS otherwise.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     inputs = ReportInputs(Path(d), Path(d))
    ...     missing = derive_verdict(inputs)[0]
    ...     _ = (Path(d) / "summary.csv").write_text("controller,property,violations,gating\\n"
    ...                                              "blf-sign,input_bound,0,True\\nnaive,input_bound,4,False\\n")
    ...     passed = derive_verdict(inputs)[0]
    ...     _ = (Path(d) / "mutants.csv").write_text("mutant,caught\\nflip-sign,False\\n")
    ...     failed = derive_verdict(inputs)
    >>> str(missing), str(passed), (str(failed[0]), failed[1])
    ('UNKNOWN', 'PASS', ('FAIL', ['mutant flip-sign not caught']))
    """
    prov = _provenance(inputs.verify)
    if isinstance(prov.get("verdict"), str):
        if prov["verdict"] in {v.value for v in Verdict}:
            return Verdict(prov["verdict"]), [f"recorded by the run in {inputs.verify / 'provenance.json'}"]
        return Verdict.UNKNOWN, [f"{inputs.verify / 'provenance.json'} records an unknown verdict "
                                 f"{prov['verdict']!r} (one of {[str(v) for v in Verdict]})"]
    reasons: list[str] = []
    summary, err = _read_csv(inputs.verify / "summary.csv") if (inputs.verify / "summary.csv").is_file() \
        else (None, "missing: no verify run yet (coverage-ctrl verify writes it)")
    if summary is None:
        return Verdict.UNKNOWN, [f"{inputs.verify / 'summary.csv'}: {err}"]
    if not {"controller", "violations"} <= set(summary.columns):
        return Verdict.UNKNOWN, [f"{inputs.verify / 'summary.csv'} lacks the columns 'controller' and 'violations'"]
    gating = summary[summary["gating"].map(_truthy)] if "gating" in summary.columns else summary
    bad = gating[gating["violations"].fillna(0).astype(float) > 0]
    for r in bad.itertuples():
        reasons.append(f"{r.controller} violates {getattr(r, 'property', '?')} ({r.violations} examples)")
    gating_names = set(gating["controller"].astype(str))
    if (inputs.verify / "mutants.csv").is_file():
        mut, _ = _read_csv(inputs.verify / "mutants.csv")
        if mut is not None and {"mutant", "caught"} <= set(mut.columns):
            for r in mut[~mut["caught"].map(_truthy)].itertuples():
                reasons.append(f"mutant {r.mutant} not caught")
    if (inputs.verify / "scenarios.csv").is_file():
        sc, _ = _read_csv(inputs.verify / "scenarios.csv")
        if sc is not None and {"controller", "violations"} <= set(sc.columns):
            viol = sc[sc["controller"].astype(str).isin(gating_names) & (_text(sc["violations"]) != "")]
            for r in viol.itertuples():
                reasons.append(f"{r.controller} on {getattr(r, 'scenario', '?')}: {r.violations}")
    return (Verdict.FAIL if reasons else Verdict.PASS), reasons or ["derived from the CSVs: no violation by a gating "
                                                        "controller, every mutant caught"]


def _tracked(folder: Path) -> dict[Path, str]:
    """Files of ``folder`` tracked by git and unmodified, with the commit that last changed each (one git call
    per file; empty outside a repository)."""
    if not folder.is_dir():
        return {}
    try:
        listed = subprocess.run(["git", "ls-files", "--modified", "--others", "--exclude-standard", "-z", "."],
                                cwd=folder, capture_output=True, text=True, timeout=10)
        tracked = subprocess.run(["git", "ls-files", "-z", "."], cwd=folder, capture_output=True, text=True,
                                 timeout=10)
    except (OSError, subprocess.SubprocessError):
        return {}
    if listed.returncode or tracked.returncode:
        return {}
    changed = {folder / f for f in listed.stdout.split("\0") if f}
    out = {}
    for f in (folder / f for f in tracked.stdout.split("\0") if f):
        if f in changed or f.parent != folder:
            continue
        log = subprocess.run(["git", "log", "-1", "--format=%h %cs", "--", f.name], cwd=folder,
                             capture_output=True, text=True, timeout=10)
        if log.returncode == 0 and log.stdout.strip():
            out[f] = log.stdout.strip()
    return out


def _file_provenance(folder: Path, rec: dict[str, Any]) -> list[tuple[str, str]]:
    """Per file of ``folder``: where it comes from, as the files record it (never their mtime, which on a fresh
    clone is the clone's time): a tracked, unmodified file by the commit that last changed it; another by the
    run its folder's ``provenance.json`` records, or as unrecorded."""
    tracked = _tracked(folder)
    run = (f"not tracked; the provenance.json of its folder records a run of {rec.get('time_utc', '?')} (revision "
           f"{rec.get('git_revision') or '?'})" if rec else "not tracked, and no provenance.json records its run")
    rows = []
    for p in sorted(folder.iterdir()) if folder.is_dir() else []:
        if p.is_file() and not p.name.startswith(".") and p.name != "provenance.json":
            where = f"tracked, last changed in commit {tracked[p]}" if p in tracked else run
            rows.append((f"{folder.name} file", f"{p} ({p.stat().st_size} bytes; {where})"))
    return rows


def _provenance(folder: Path) -> dict[str, Any]:
    try:
        rec = json.loads((folder / "provenance.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return rec if isinstance(rec, dict) else {}


_INLINE = [(re.compile(r"`([^`]+)`"), r"<code>\1</code>"), (re.compile(r"\*\*([^*]+)\*\*"), r"<strong>\1</strong>"),
           (re.compile(r"(?<![*\w])\*([^*\s][^*]*)\*(?!\w)"), r"<em>\1</em>")]


def _inline(text: str) -> str:
    out = html.escape(text, quote=False)
    for pat, rep in _INLINE:
        out = pat.sub(rep, out)
    return out


def markdown_to_html(text: str) -> str:
    r"""The Markdown the ledger uses (headings, paragraphs, lists, pipe tables, code spans, bold) as HTML.

    Everything is escaped first: no markup in the source reaches the page.

    Examples
    --------
    >>> markdown_to_html("## T\n\n| a |\n| --- |\n| `<x>` |")
    '<h4>T</h4>\n<table data-table="markdown"><tr><th>a</th></tr>\n<tr><td><code>&lt;x&gt;</code></td></tr></table>'
    """
    blocks, para, lines = [], [], text.splitlines()
    i = 0

    def flush() -> None:
        if para:
            blocks.append("<p>" + _inline(" ".join(para)) + "</p>")
            para.clear()

    while i < len(lines):
        line = lines[i].rstrip()
        if not line.strip():
            flush()
            i += 1
            continue
        m = re.match(r"^(#{1,6})\s+(.*)$", line)
        if m:
            flush()
            level = min(len(m.group(1)) + 2, 6)  # the page has h1/h2 of its own
            blocks.append(f"<h{level}>{_inline(m.group(2))}</h{level}>")
            i += 1
            continue
        if line.lstrip().startswith("|"):
            flush()
            rows = []
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
                if not all(re.fullmatch(r":?-{3,}:?", c) for c in cells if c):
                    rows.append(cells)
                i += 1
            body = ["<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in rows[0]) + "</tr>"] if rows else []
            body += ["<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in rows[1:]]
            blocks.append('<table data-table="markdown">' + "\n".join(body) + "</table>")
            continue
        if re.match(r"^\s*([-*]|\d+\.)\s+", line):
            flush()
            items = []
            while i < len(lines) and re.match(r"^\s*([-*]|\d+\.)\s+", lines[i]):
                item = [re.sub(r"^\s*([-*]|\d+\.)\s+", "", lines[i])]
                i += 1
                while i < len(lines) and lines[i].startswith("  ") and lines[i].strip() and \
                        not re.match(r"^\s*([-*]|\d+\.)\s+", lines[i]):
                    item.append(lines[i].strip())
                    i += 1
                items.append("<li>" + _inline(" ".join(item)) + "</li>")
            blocks.append("<ul>" + "".join(items) + "</ul>")
            continue
        if line.startswith("```"):
            flush()
            code = []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                code.append(lines[i])
                i += 1
            i += 1
            blocks.append("<pre>" + html.escape("\n".join(code)) + "</pre>")
            continue
        para.append(line.strip())
        i += 1
    flush()
    return "\n".join(blocks)


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f'<td class="num">{v:.6g}</td>' if v == v else "<td></td>"  # an empty CSV cell, not "nan"
    if isinstance(v, int | bool) or type(v).__module__ == "numpy":
        return f'<td class="num">{html.escape(str(v))}</td>'
    return f"<td>{html.escape('' if v is None or v != v else str(v))}</td>"


def _table(df: Any, name: str, bad: Any = None) -> str:
    """``df`` as an HTML table, every column, at most :data:`MAX_ROWS` rows; ``bad``: rows to highlight."""
    head = "<tr>" + "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns) + "</tr>"
    rows = []
    for k, (_, r) in enumerate(df.head(MAX_ROWS).iterrows()):
        cls = ' class="bad"' if bad is not None and bool(bad.iloc[k]) else ""
        rows.append(f"<tr{cls}>" + "".join(_cell(v) for v in r.tolist()) + "</tr>")
    more = f'<p class="note">{len(df) - MAX_ROWS} more rows in the file.</p>' if len(df) > MAX_ROWS else ""
    return (f'<div class="tablewrap"><table data-table="{html.escape(name)}" data-rows="{len(df)}">'
            f"<thead>{head}</thead><tbody>{''.join(rows)}</tbody></table></div>{more}")


def _bad_rows(section: str, df: Any) -> Any:
    cols = set(df.columns)
    if section == "properties" and "violations" in cols:
        v = df["violations"].fillna(0).astype(float) > 0
        return v & df["gating"].map(_truthy) if "gating" in cols else v
    if section == "mutants" and "caught" in cols:
        return ~df["caught"].map(_truthy)
    if section == "scenarios" and "violations" in cols:
        return _text(df["violations"]) != ""
    if section == "quality" and "status" in cols:
        return df["status"].astype(str) != StatusCode.COMPLETED
    return None


def _missing(path: Path, producer: str) -> str:
    return (f'<p class="missing" data-missing="{html.escape(str(path))}">Missing: <code>{html.escape(str(path))}'
            f"</code> (written by <code>{html.escape(producer)}</code>).</p>")


_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _png(path: Path) -> str:
    """The figure embedded, or (a broken link, an unreadable file, bytes that are no PNG) a note naming it."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        return (f'<p class="missing">Unreadable figure: <code>{html.escape(str(path))}</code>: '
                f"{html.escape(str(exc))}</p>")
    if not raw.startswith(_PNG_MAGIC):
        return f'<p class="missing">Not a PNG file: <code>{html.escape(str(path))}</code></p>'
    data = base64.b64encode(raw).decode("ascii")
    return (f'<figure data-figure="{html.escape(path.name)}"><img alt="{html.escape(path.stem)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{html.escape(str(path))}</figcaption></figure>')


def _paper_section(folder: Path, missing: list[str]) -> str:
    """The paper reproduction: what its run recorded (``provenance.json``) and its figures."""
    figures = [_png(p) for p in (sorted(folder.glob("*.png")) if folder.is_dir() else [])]
    if not figures:
        missing.append(f"{folder}/*.png")
        return ('<section id="paper"><h2>Paper reproduction</h2>'
                + _missing(folder / "*.png", "coverage-ctrl reproduce paper") + "</section>")
    for stem in PAPER_FIGURES:  # one of the run's figures gone: named, as every expected file
        if not (folder / f"{stem}.png").is_file():
            missing.append(str(folder / f"{stem}.png"))
            figures.insert(0, _missing(folder / f"{stem}.png", "coverage-ctrl reproduce paper"))
    rec = _provenance(folder)
    run = rec.get("run") if isinstance(rec.get("run"), str) else None
    note = (f'<p class="note">{html.escape(run)}</p>' if run else
            f'<p class="note">{html.escape(str(folder))}: no provenance.json records the run.</p>')
    return '<section id="paper"><h2>Paper reproduction</h2>' + note + "".join(figures) + "</section>"


def _leaderboard_section(folder: Path) -> str:
    """The leaderboard (``coverage-ctrl compare``), if one was run into ``folder``: its tables and figures."""
    md = folder / "leaderboard.md"
    if not md.is_file():
        return ('<section id="leaderboard"><h2>Leaderboard</h2><p class="note">No leaderboard in '
                f"<code>{html.escape(str(folder))}</code> (optional: <code>coverage-ctrl compare --out "
                f"{html.escape(str(folder))}</code>).</p></section>")
    figures = "".join(_png(p) for p in sorted(folder.glob("leaderboard-*.png")))
    return (f'<section id="leaderboard"><h2>Leaderboard</h2><div data-file="{html.escape(str(md))}">'
            f"{markdown_to_html(md.read_text(encoding='utf-8', errors='replace'))}</div>{figures}</section>")


def render_report(inputs: ReportInputs, *, title: str = "coverage-ctrl report") -> tuple[str, list[str]]:
    """The report's HTML and the list of expected files that are missing.

    Examples
    --------
    With empty folders every expected file is named as missing:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     page, missing = render_report(ReportInputs(Path(d) / "verify", Path(d) / "bench"))
    >>> page.startswith("<!DOCTYPE html>"), 'data-verdict="UNKNOWN"' in page
    (True, True)
    >>> [Path(m).name for m in missing]
    ['*.png', 'claims.md', 'summary.csv', 'mutants.csv', 'scenarios.csv', 'quality.csv', 'speed.csv', '*.png']
    """

    verdict, reasons = derive_verdict(inputs)
    missing: list[str] = []
    parts = [f"<h1>{html.escape(title)}</h1>",
             '<section id="verdict"><h2>Verdict</h2>'
             f'<div class="verdict {html.escape(verdict)}" data-verdict="{html.escape(verdict)}">'
             f"{html.escape(verdict)}</div><ul>" + "".join(f"<li>{html.escape(r)}</li>" for r in reasons[:50])
             + (f"<li>... {len(reasons) - 50} more</li>" if len(reasons) > 50 else "") + "</ul></section>"]
    parts.append(_paper_section(inputs.paper, missing))
    parts.append(_leaderboard_section(inputs.compare))
    shown: set[Path] = set()
    for folder, name, section, heading, producer in EXPECTED:
        path = inputs.folder(folder) / name
        parts.append(f'<section id="{section}"><h2>{html.escape(heading)}</h2>')
        if not path.is_file():
            missing.append(str(path))
            parts.append(_missing(path, producer))
        elif name.endswith(".md"):
            shown.add(path)
            parts.append(f'<div data-file="{html.escape(str(path))}">'
                         f"{markdown_to_html(path.read_text(encoding='utf-8', errors='replace'))}</div>")
        else:
            shown.add(path)
            df, err = _read_csv(path)
            if df is None:
                parts.append(f'<p class="missing">Unreadable: <code>{html.escape(str(path))}</code>: '
                             f"{html.escape(str(err))}</p>")
            else:
                parts.append(f'<p class="note">{html.escape(str(path))}: {len(df)} rows, {len(df.columns)} '
                             "columns.</p>" + _table(df, name, _bad_rows(section, df)))
        parts.append("</section>")
    others = []
    for folder in ("verify", "bench"):
        d = inputs.folder(folder)
        for path in sorted(d.glob("*.csv")) if d.is_dir() else []:
            if path not in shown and not (path.is_symlink() and not path.exists()):  # a broken link: not a table
                df, err = _read_csv(path)
                others.append(f"<h3>{html.escape(str(path))}</h3>" + (
                    _table(df, path.name) if df is not None else f'<p class="missing">{html.escape(str(err))}</p>'))
    parts.append('<section id="other-tables"><h2>Other tables</h2>'
                 + ("".join(others) or '<p class="note">None.</p>') + "</section>")
    figures = []
    for folder in ("verify", "bench"):
        d = inputs.folder(folder)
        figures += [_png(p) for p in (sorted(d.glob("*.png")) if d.is_dir() else [])]
    if not figures:
        missing.append(f"{inputs.bench}/*.png")
    parts.append('<section id="figures"><h2>Figures</h2>'
                 + ("".join(figures) or _missing(inputs.bench / "*.png", "nox -s bench")) + "</section>")
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
    prov_rows = [("coverage-ctrl version", __version__), ("git revision", git_revision() or "not available"),
                 ("report written", now)]
    for folder in ("paper", "verify", "bench"):
        rec = _provenance(inputs.folder(folder))
        if not rec:
            where = inputs.folder(folder) / "provenance.json"
            prov_rows.append((f"{folder} run", f"{where} cannot be read as a JSON object" if where.exists()
                              else f"no {where}"))
        for k, v in sorted(rec.items()):
            prov_rows.append((f"{folder}: {k}", json.dumps(v) if not isinstance(v, str) else v))
        prov_rows += _file_provenance(inputs.folder(folder), rec)
    parts.append('<section id="provenance"><h2>Provenance</h2><table data-table="provenance">'
                 + "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in prov_rows)
                 + "</table>"
                 + (f'<p id="missing-files">Missing files: {", ".join(html.escape(m) for m in missing)}</p>'
                    if missing else '<p id="missing-files">No expected file is missing.</p>') + "</section>")
    page = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}: '
            f"{html.escape(verdict)}</title><style>{_CSS}</style></head><body>\n" + "\n".join(parts)
            + "\n</body></html>\n")
    return page, missing


def write_report(out: str | os.PathLike[str], *, verify: str | os.PathLike[str] = "reports/verify",
                 bench: str | os.PathLike[str] = "reports/bench",
                 paper: str | os.PathLike[str] | None = None) -> tuple[Path, list[str]]:
    """Write the report to ``out`` (atomically); return its path and the missing files.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path, missing = write_report(f"{d}/report.html", verify=f"{d}/verify", bench=f"{d}/bench")
    ...     text = path.read_text()
    >>> path.name, len(missing), '<section id="provenance">' in text   # paper: the verify folder's sibling
    ('report.html', 8, True)
    """
    page, missing = render_report(ReportInputs(Path(verify), Path(bench), None if paper is None else Path(paper)))
    return write_text(out, page), missing
