"""The HTML report: built from small fixture folders, checked as HTML and in a real headless browser."""

import json
import re
import shutil
import subprocess
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import pytest

from coverage_ctrl.apps.cli import main
from coverage_ctrl.apps.html_report import EXPECTED, ReportInputs, derive_verdict, write_report

ROOT = Path(__file__).resolve().parents[1]
SECTIONS = ("verdict", "paper", "claims", "properties", "mutants", "scenarios", "quality", "speed", "figures", "provenance")
TABLES = ("summary.csv", "mutants.csv", "scenarios.csv", "quality.csv", "speed.csv", "markdown", "provenance")

SUMMARY = """property,controller,gating,examples,violations,worst_value,worst_case,minimal_counterexample,seconds,a_new_column
input_bounds,blf-sign,True,100,0,0.97,agent 0,,1.5,first
blf_invariance,blf-sign,True,40,0,-3.2,slack 0.1,,9.0,second
input_bounds,unsaturated,False,100,12,2.6,agent 2,agent 2: u=2.6 rad/s w_max=1 <script>,2.0,third
"""
MUTANTS = """mutant,caught,by_property,detail
printed-appendix-gradient,True,finite_differences,rel err 1.5
gamma-above-eq16,True,input_bounds,u = 1.2 w_max
"""
SCENARIOS = """scenario,controller,status,max_u_over_w_max,violations
paper,blf-sign,completed,1.0,
random-0,blf-sign,completed,0.99,
"""
CLAIMS = """# Claims of the paper

| claim | verdict | evidence |
| --- | --- | --- |
| V' <= 0 (eq. 14) | **fails** step by step | `blf_invariance`: 40 examples |
| input constraint | holds | mutant `gamma-above-eq16` caught |

* a list item with `code`
"""
QUALITY = "controller,scenario,seed,status,convergence_time\nblf-sign,paper,0,completed,29.0\nnaive-clip,paper,0,left_region,\n"
SPEED = "case,region,density,n,min_s,ratio_to_delaunay\ntessellate,square,uniform,100,0.001,7.4\n"


def _png(path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1, 2], [2, 0, 1])
    ax.set_title("fixture figure")
    fig.savefig(path, format="png", dpi=60)
    plt.close(fig)


@pytest.fixture
def folders(tmp_path):
    v, b = tmp_path / "reports" / "verify", tmp_path / "reports" / "bench"
    v.mkdir(parents=True)
    b.mkdir()
    for folder, name, text in ((v, "summary.csv", SUMMARY), (v, "mutants.csv", MUTANTS),
                               (v, "scenarios.csv", SCENARIOS), (v, "claims.md", CLAIMS),
                               (b, "quality.csv", QUALITY), (b, "speed.csv", SPEED),
                               (b, "quality_convergence.csv", "t,err\n0,1.0\n1,0.5\n")):
        (folder / name).write_text(text)
    _png(b / "speed.png")
    paper = tmp_path / "reports" / "paper"  # the verify folder's sibling: what reproduce paper writes
    paper.mkdir()
    for stem in ("fig1_blf", "fig2_cvt", "fig3_trajectories", "fig4_inputs"):
        _png(paper / f"{stem}.png")
    (paper / "provenance.json").write_text(json.dumps({"run": "the paper run, dt 0.05 s over 400 s: completed",
                                                       "time_utc": "2026-12-20T10:00:00Z"}))
    return v, b


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.tables, self.srcs, self.verdict, self.text = set(), [], [], None, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "table":
            self.tables.append(a.get("data-table"))
        for key in ("src", "href"):
            if key in a:
                self.srcs.append(a[key])
        if "data-verdict" in a:
            self.verdict = a["data-verdict"]

    def handle_data(self, data):
        self.text.append(data)


def _parse(page: str) -> _Collect:
    p = _Collect()
    p.feed(page)
    return p


def test_report_holds_every_section_table_and_figure_self_contained(folders, tmp_path):
    v, b = folders
    out, missing = write_report(tmp_path / "report.html", verify=v, bench=b)
    assert missing == []
    page = _parse(out.read_text())
    assert set(SECTIONS) <= page.ids
    assert set(TABLES) <= set(page.tables) and "quality_convergence.csv" in page.tables  # an extra CSV too
    assert page.verdict == "PASS"  # the only violation is by a non-gating baseline
    assert page.srcs and all(s.startswith("data:image/png;base64,") for s in page.srcs)  # no network, no files
    text = " ".join(page.text)
    assert "a_new_column" in text and "third" in text  # a column the report does not know is shown
    assert "<script>" in text and "<script>" not in out.read_text()  # escaped, never markup
    assert "No expected file is missing." in text
    assert ">nan<" not in out.read_text()  # empty cells stay empty


def test_missing_files_are_named_and_the_rest_still_shown(folders, tmp_path):
    v, b = folders
    shutil.rmtree(b)
    (v / "mutants.csv").unlink()
    out, missing = write_report(tmp_path / "r.html", verify=v, bench=b)
    assert str(v / "mutants.csv") in missing and str(b / "quality.csv") in missing and str(b / "speed.csv") in missing
    page = out.read_text()
    for m in (v / "mutants.csv", b / "quality.csv", b / "speed.csv"):
        assert f'data-missing="{m}"' in page
    assert _parse(page).verdict == "PASS" and "summary.csv" in _parse(page).tables


@pytest.mark.parametrize(
    ("folder", "name", "text", "reason"),
    [("verify", "summary.csv", SUMMARY.replace("blf_invariance,blf-sign,True,40,0", "blf_invariance,blf-sign,True,40,3"),
      "blf-sign violates blf_invariance"),
     ("verify", "mutants.csv", MUTANTS.replace("gamma-above-eq16,True", "gamma-above-eq16,False"),
      "mutant gamma-above-eq16 not caught"),
     ("verify", "scenarios.csv", SCENARIOS.replace("random-0,blf-sign,completed,0.99,", "random-0,blf-sign,left_region,0.99,left"),
      "blf-sign on random-0: left")],
)
def test_the_verdict_read_back_fails_on_any_gating_failure(folders, folder, name, text, reason):
    v, b = folders
    (v if folder == "verify" else b).joinpath(name).write_text(text)
    verdict, reasons = derive_verdict(ReportInputs(v, b))
    assert verdict == "FAIL" and any(reason in r for r in reasons), reasons


def test_no_summary_is_no_verdict_and_a_recorded_verdict_wins(folders):
    v, b = folders
    (v / "summary.csv").unlink()
    assert derive_verdict(ReportInputs(v, b))[0] == "UNKNOWN"
    (v / "provenance.json").write_text(json.dumps({"verdict": "ERROR", "profile": "ci"}))
    assert derive_verdict(ReportInputs(v, b))[0] == "ERROR"


def test_report_command_and_the_verify_step(folders, tmp_path, capsys):
    from coverage_ctrl.apps.cli import _report_step

    v, b = folders
    assert main(["report", "--verify", str(v), "--bench", str(b), "--out", str(tmp_path / "x" / "r.html")]) == 0
    assert (tmp_path / "x" / "r.html").is_file() and "wrote" in capsys.readouterr().out
    _report_step(v, verdict="PASS", command="verify", profile="ci")
    prov = json.loads((v / "provenance.json").read_text())
    assert prov["verdict"] == "PASS" and prov["profile"] == "ci" and prov["hypothesis_seed"].startswith("derandomised")
    page = (v / "report.html").read_text()  # inside the verify folder; the sibling bench folder is read
    assert "speed.csv" in _parse(page).tables
    assert 'data-verdict="PASS"' in page and "hypothesis_seed" in page and prov["time_utc"] in page


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def _headless(browser: str, *args: str) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                               "--no-first-run", "--disable-background-networking", "--disable-component-update",
                               "--disable-sync", f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=180)


@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (apt-get install chromium; .ci/run does)")
def test_report_renders_in_headless_chromium(folders, tmp_path):
    v, b = folders
    (v / "mutants.csv").unlink()  # one missing file, to see it named in the rendered page
    out, _ = write_report(tmp_path / "report.html", verify=v, bench=b)
    browser = _chromium()
    dom = _headless(browser, "--dump-dom", out.resolve().as_uri())
    assert dom.returncode == 0, dom.stderr[-2000:]
    html = dom.stdout
    assert re.search(r'data-verdict="PASS"[^>]*>PASS<', html)
    page = _parse(html)
    assert set(SECTIONS) <= page.ids
    assert set(TABLES) - {"mutants.csv"} <= set(page.tables)
    assert f'data-missing="{v / "mutants.csv"}"' in html
    shots = ROOT / "reports" / "screenshots"
    shots.mkdir(parents=True, exist_ok=True)
    shot = shots / "report.png"
    shot.unlink(missing_ok=True)
    res = _headless(browser, f"--screenshot={shot}", "--window-size=1400,2400", "--hide-scrollbars",
                    out.resolve().as_uri())
    assert res.returncode == 0 and shot.is_file(), res.stderr[-2000:]
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 10_000


def test_expected_files_are_the_ones_the_docs_name():
    readme = (ROOT / "reports" / "README.md").read_text()
    for folder, name, *_ in EXPECTED:
        assert f"{folder}/{name}" in readme


def test_the_paper_reproduction_comes_first_and_no_file_is_dated_by_its_mtime(folders, tmp_path):
    # issue 23: after the README's `coverage-ctrl reproduce paper` the report showed none of its figures, and it
    # dated every file by its mtime (on a fresh clone, the clone's time)
    import os

    v, b = folders
    for f in [*b.iterdir(), *(v.parent / "paper").iterdir()]:
        os.utime(f, (978307200, 978307200))  # 2001-01-01
    out, _ = write_report(tmp_path / "r.html", verify=v, bench=b)
    page = out.read_text()
    assert page.index('<section id="paper">') < page.index('<section id="claims">')
    paper = page[page.index('<section id="paper">'):page.index('<section id="claims">')]
    assert paper.count("<img") == 4 and "the paper run, dt 0.05 s over 400 s: completed" in paper
    assert "2001" not in page
    assert "the provenance.json of its folder records a run of 2026-12-20T10:00:00Z" in page  # the paper's files
    assert "not tracked, and no provenance.json records its run" in page  # the bench fixture's
    shutil.rmtree(v.parent / "paper")
    out, missing = write_report(tmp_path / "r.html", verify=v, bench=b)
    assert str(v.parent / "paper" / "*.png") in missing
    assert "coverage-ctrl reproduce paper" in out.read_text()


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="needs the git checkout (tracked files)")
def test_a_tracked_file_is_dated_by_the_commit_that_last_changed_it(tmp_path):
    out, _ = write_report(tmp_path / "r.html", verify=tmp_path / "none", bench=ROOT / "reports" / "bench",
                          paper=tmp_path / "none")
    page = out.read_text()
    rev = subprocess.run(["git", "log", "-1", "--format=%h %cs", "--", "reports/bench/speed.csv"], cwd=ROOT,
                         capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--", "reports/bench/speed.csv"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    if dirty:
        pytest.skip("reports/bench/speed.csv is modified in this checkout")
    assert f"speed.csv ({(ROOT / 'reports' / 'bench' / 'speed.csv').stat().st_size} bytes; tracked, last changed " \
           f"in commit {rev})" in page


def test_a_missing_paper_figure_is_named_and_a_broken_figure_never_aborts_the_report(folders, tmp_path):
    # attack finds: a deleted fig2 went unnamed; a dangling PNG link aborted the whole report (exit 2)
    v, b = folders
    paper = v.parent / "paper"
    (paper / "fig2_cvt.png").unlink()
    (paper / "fig3_trajectories.png").unlink()
    (paper / "fig3_trajectories.png").symlink_to(tmp_path / "gone.png")
    (b / "junk.png").write_bytes(b"not a png")
    out, missing = write_report(tmp_path / "r.html", verify=v, bench=b)
    page = out.read_text()
    assert str(paper / "fig2_cvt.png") in missing and f'data-missing="{paper / "fig2_cvt.png"}"' in page
    assert "Unreadable figure" in page and "Not a PNG file" in page


def test_an_unreadable_provenance_and_a_broken_table_link_are_said_as_such(folders, tmp_path):
    v, b = folders
    (v / "provenance.json").write_text("{not json")
    (b / "extra.csv").symlink_to(tmp_path / "gone.csv")
    out, _ = write_report(tmp_path / "r.html", verify=v, bench=b)
    page = out.read_text()
    assert "provenance.json cannot be read as a JSON object" in page
    assert "gone.csv" not in page and "FileNotFoundError" not in page
