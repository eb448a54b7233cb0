"""The offline book site (replica.book.site), the notebook display of saved artifacts
(replica.book.figures.save in a kernel) and the prose the claims module gives the reader."""

import base64
import json
import os
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from replica.book import claims, figures, site  # noqa: E402
from replica.book.reproduce import keep_notebook  # noqa: E402

PNG = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg==")


def _nb(cells, papermill=None):
    return {"nbformat": 4, "nbformat_minor": 5, "cells": cells,
            "metadata": {"papermill": papermill or {"exception": False},
                         "kernelspec": {"name": "python3", "display_name": "Python 3",
                                        "language": "python"},
                         "language_info": {"name": "python"}}}


def _code(outputs, status="completed"):
    return {"cell_type": "code", "execution_count": 1, "source": "x = 1",
            "metadata": {"papermill": {"status": status}}, "outputs": outputs}


def _md(text):
    return {"cell_type": "markdown", "metadata": {}, "source": text}


FIG_OUT = {"output_type": "display_data", "data": {"image/png": base64.b64encode(PNG).decode(),
                                                   "text/plain": "<Image>"},
           "metadata": {figures.ARTIFACT_KEY: "ch1/fig1.1.png"}}
STDERR = {"output_type": "stream", "name": "stderr", "text": " 40%|####  | 4/10 [00:01<00:02]"}
WIDGET = {"output_type": "display_data", "metadata": {},
          "data": {"application/vnd.jupyter.widget-view+json": {"model_id": "x"},
                   "text/plain": "HBox(...)"}}


# ---------------------------------------------------------------------------- notebooks
def test_an_unfinished_notebook_is_refused_naming_the_cell():
    err = {"output_type": "error", "ename": "ValueError", "evalue": "bad", "traceback": []}
    with pytest.raises(site.NotebookNotFinished, match=r"ch01\.ipynb: cell 1 failed "
                                                       r"\(ValueError: bad\)"):
        site.clean_notebook(_nb([_md("# T"), _code([err])]), "ch01.ipynb")
    with pytest.raises(site.NotebookNotFinished, match="cell 0 did not complete"):
        site.clean_notebook(_nb([_code([], status="pending")]))
    with pytest.raises(site.NotebookNotFinished, match="papermill recorded an exception"):
        site.clean_notebook(_nb([_code([])], papermill={"exception": True}))


def test_kept_notebooks_leave_figures_out_and_the_site_puts_them_back(tmp_path):
    executed = tmp_path / "run.ipynb"
    table = {"output_type": "display_data", "data": {"text/html": "<table></table>"},
             "metadata": {}}
    executed.write_text(json.dumps(_nb([_code([FIG_OUT, table, STDERR, WIDGET])], papermill={
        "exception": False, "input_path": "/build/staging/ch01.ipynb",
        "output_path": "/build/book/ch01.ipynb", "parameters": {"mode": "full"}})))
    kept = keep_notebook(executed, tmp_path / "figures" / "notebooks" / "ch01.ipynb")
    # no path of the build machine is kept; the run's parameters are
    assert json.loads(kept.read_text())["metadata"]["papermill"] == {
        "exception": False, "parameters": {"mode": "full"}}
    out = json.loads(kept.read_text())["cells"][0]["outputs"]
    # the figure is a link to its PNG by relative path; stderr and widgets are gone
    assert out[0]["data"] == {"text/markdown": "![fig1.1](../ch1/fig1.1.png)"}
    assert out[1] == table                                  # other outputs untouched
    assert len(out) == 2
    nb = json.loads(kept.read_text())
    with pytest.raises(FileNotFoundError, match="ch1/fig1.1.png"):
        site.clean_notebook(nb, "ch01.ipynb", tmp_path / "figures")
    (tmp_path / "figures" / "ch1").mkdir(parents=True)
    (tmp_path / "figures" / "ch1" / "fig1.1.png").write_bytes(PNG)
    clean = site.clean_notebook(nb, "ch01.ipynb", tmp_path / "figures")
    outs = clean["cells"][0]["outputs"]
    assert len(outs) == 2
    assert base64.b64decode(outs[0]["data"]["image/png"]) == PNG
    assert "text/plain" not in outs[0]["data"] and "text/markdown" not in outs[0]["data"]
    assert "image/png" not in nb["cells"][0]["outputs"][0]["data"]          # a copy


# ---------------------------------------------------------------------------- display
class _Shown(list):
    def __call__(self, obj, **kw):
        self.append((obj, kw))


def test_save_shows_the_artifact_with_its_thesis_caption_and_closes_the_figure(
        tmp_path, monkeypatch):
    from IPython import display as ipd
    shown = _Shown()
    monkeypatch.setattr(ipd, "display", shown)
    monkeypatch.setattr(figures, "_in_kernel", lambda: True)
    run = figures.begin("ch05_test", mode="smoke", out=tmp_path)
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1], [0, 1])
    figures.save(fig, "fig5.14", run=run)
    assert not plt.fignum_exists(fig.number)                # shown once, then closed
    head, img = shown[0][0], shown[1]
    assert head.data.startswith("**Fig. 5.14** (fig5.14): ")
    assert head.data.endswith(figures.thesis_caption("fig5.14"))
    assert img[1]["metadata"] == {figures.ARTIFACT_KEY: "ch5/fig5.14.png"}
    assert img[0].data == (tmp_path / "ch5" / "fig5.14.png").read_bytes()
    shown.clear()
    df = pd.DataFrame({"x": range(figures.SHOW_ROWS + 5)})
    figures.save(df, "ch5.3-own-table", run=run, caption="an own table")
    assert shown[0][0].data == "**ch5.3-own-table**: an own table"
    assert shown[1][0].data.count("<td>") == figures.SHOW_ROWS           # the first rows
    assert f"First {figures.SHOW_ROWS} of {figures.SHOW_ROWS + 5} rows" in shown[2][0].data
    shown.clear()
    figures.save(df, "ch5.3-quiet", run=run, show=False)
    assert shown == []


def test_save_shows_nothing_outside_a_kernel(tmp_path, monkeypatch):
    from IPython import display as ipd
    shown = _Shown()
    monkeypatch.setattr(ipd, "display", shown)
    run = figures.begin("ch05_test", mode="smoke", out=tmp_path)
    fig = plt.figure()
    figures.save(fig, "fig5.15", run=run)
    assert shown == [] and plt.fignum_exists(fig.number)
    plt.close(fig)


def test_assumptions_come_back_as_prose(tmp_path):
    run = figures.begin("ch05_test", mode="smoke", out=tmp_path)
    md = claims.assume("first thing", "second thing", run=run)
    assert md.data == "- first thing\n- second thing"
    claims.assume("first thing", run=run)                   # recorded once
    data = json.loads((tmp_path / "claims" / "ch05_test.json").read_text())
    assert data["assumptions"] == ["first thing", "second thing"]
    with pytest.raises(ValueError, match="non-empty string"):
        claims.assume("ok", "  ", run=run)


def _ledger():
    return pd.DataFrame([
        {"id": "c5.3-a", "quantity": "rate a", "thesis": "80", "replica": "10",
         "tolerance": "10", "verdict": "deviates", "note": "the state is aliased",
         "tier": "experiment", "mode": "full"},
        {"id": "c5.3-b", "quantity": "rate b", "thesis": "15", "replica": "14",
         "tolerance": "8", "verdict": "reproduced", "note": "", "tier": "calibrated",
         "mode": "full"},
        {"id": "c3.1-c", "quantity": "error | x", "thesis": "1", "replica": "1",
         "tolerance": "0", "verdict": "reproduced", "note": "", "tier": "printed value",
         "mode": "full"}])


def test_the_claims_table_reads_as_markdown():
    md = claims.ledger_markdown(_ledger(), "c5.").data
    lines = md.splitlines()
    assert lines[0].startswith("| claim | quantity | thesis | replica")
    assert "| c5.3-a | rate a | 80 | 10 | 10 | **deviates** | experiment |" in lines
    assert "c3.1-c" not in md
    assert md.endswith("- **c5.3-a** (deviates): the state is aliased")
    assert "error / x" in claims.ledger_markdown(_ledger(), ("c3.",)).data   # pipes escaped
    with pytest.raises(ValueError, match="no claims whose id starts with"):
        claims.ledger_markdown(_ledger(), "c9.")
    with pytest.raises(TypeError, match="prefix"):
        claims.ledger_markdown(_ledger(), 5)


def test_the_index_is_generated_from_the_ledger_and_the_run_log(tmp_path):
    _ledger().to_csv(tmp_path / "claims.csv", index=False)
    (tmp_path / "RUN.json").write_text(json.dumps({"ch05_architecture": {
        "mode": "full", "seed": 0, "commit": "0123456789abcdef", "wall_s": 600.0,
        "finished": "2026-12-15 16:00 UTC",
        "machine": {"cores": 2, "memory_gib": 23.5, "cpu": "x86"}}}))
    text = site.index_markdown(tmp_path, {"ch05_architecture": "Chapter 5"})
    assert ("| ch05_architecture | full | 0 | `0123456789ab` | 10.0 min | 2026-12-15 16:00 UTC "
            "| 2 cores, 23.5 GiB, x86 |") in text
    assert "The values come from one commit." in text
    assert "- [Chapter 5](ch05_architecture.ipynb)" in text
    assert "**c5.3-a** (rate a; thesis 80, replica 10): the state is aliased" in text
    assert "c5.3-b" not in text.split("## What deviates and why")[1]


# ---------------------------------------------------------------------------- the site
def _has_browser():
    return all(Path(p).exists() for p in ("/usr/bin/chromium", "/usr/bin/chromedriver"))


def _need_browser() -> None:
    """Skip a browser test without chromium here; under CI its absence is a failure."""
    if not _has_browser():
        if os.environ.get("CI") == "true":
            pytest.fail("CI must install Debian's chromium and chromium-driver")
        pytest.skip("no chromium here")


@pytest.fixture
def tiny_project(tmp_path):
    """A project with one chapter whose executed notebook shows math, a kept figure, a
    table, a progress bar on stderr and a widget."""
    root = tmp_path / "proj"
    (root / "book").mkdir(parents=True)
    (root / "book" / "ch01_intro.py").write_text("# %%\nx = 1\n")
    fr = figures.figures_root("smoke", root)
    (fr / "ch1").mkdir(parents=True)
    (fr / "ch1" / "fig1.1.png").write_bytes(PNG)
    _ledger().to_csv(fr / "claims.csv", index=False)
    table = {"output_type": "display_data", "metadata": {},
             "data": {"text/html": "<table class='replica-table'><tr><td>1</td></tr></table>"}}
    executed = tmp_path / "ch01_intro.ipynb"
    executed.write_text(json.dumps(_nb([
        _md("# Chapter 1: a test\n\nThe rate is $\\sigma = 0.5$ and\n\n$$a^2 + b^2 = c^2$$\n"),
        _code([FIG_OUT, table, STDERR, WIDGET])])))
    keep_notebook(executed, site.notebooks_dir("smoke", root) / "ch01_intro.ipynb")
    return root


def test_the_site_builds_and_reads_well_in_a_browser(tiny_project):
    index = site.build_site("smoke", tiny_project)
    page = (index.parent / "ch01_intro.html").read_text()
    assert "mathjax/MathJax.js" in page and "cdn" not in page.lower().split("mathjax")[0][-200:]
    assert (index.parent / "_static" / "mathjax" / "MathJax.js").is_file()
    assert "4/10" not in page and "HBox" not in page        # no progress bar, no widget
    assert "Chapter 1: a test" in index.read_text()
    _need_browser()
    rows = site.check_site(index.parent, tiny_project, mode="smoke")
    assert {r["page"] for r in rows} == {"index.html", "ch01_intro.html"}
    assert (tiny_project / "build" / "site-screenshots" / "ch01_intro.png").stat().st_size > 0


def test_the_browser_check_catches_raw_tex_and_missing_figures(tiny_project):
    _need_browser()
    index = site.build_site("smoke", tiny_project)
    static = index.parent / "_static" / "mathjax"
    shutil.rmtree(static)                                   # math left unrendered
    with pytest.raises(site.SiteCheckFailed, match=r"raw TeX"):
        site.check_site(index.parent, tiny_project, mode="smoke")
    index = site.build_site("smoke", tiny_project)
    for img in (index.parent / "_images").glob("*.png"):
        img.unlink()                                        # a figure that does not load
    with pytest.raises(site.SiteCheckFailed, match=r"image\(s\) did not load"):
        site.check_site(index.parent, tiny_project, mode="smoke")



def test_the_browser_check_catches_logistics_repeats_and_overflow(tiny_project):
    _need_browser()
    index = site.build_site("smoke", tiny_project)
    page = index.parent / "ch01_intro.html"
    clean = page.read_text()

    import re
    opening = re.search(r'<div class="body"[^>]*>', clean).group(0)

    def check_with(html):                       # html added at the top of the page's body
        page.write_text(clean.replace(opening, opening + html, 1))
        site.check_site(index.parent, tiny_project, mode="smoke")

    with pytest.raises(site.SiteCheckFailed, match=r"run logistics .*127\.0\.0\.1"):
        check_with("<p>Dask dashboard at http://127.0.0.1:8787/status</p>")
    img = next(s for s in clean.split('"') if "_images/" in s and s.endswith(".png"))
    with pytest.raises(site.SiteCheckFailed, match=r"1 figure\(s\) shown more than once"):
        check_with(f'<img src="{img}">')
    with pytest.raises(site.SiteCheckFailed, match=r"run past the page.s content column"):
        check_with('<table style="width: 5000px"><tr><td>wide</td></tr></table>')
    # the same table inside a scrolling box is fine
    check_with('<div style="overflow-x: auto"><table style="width: 5000px"><tr><td>w</td>'
               '</tr></table></div>')


def test_a_missing_run_is_an_error_that_says_which_run_to_make(tmp_path):
    (tmp_path / "book").mkdir()
    (tmp_path / "book" / "ch01_intro.py").write_text("# %%\n")
    with pytest.raises(FileNotFoundError, match=r"nox -s reproduce"):
        site.build_site("full", tmp_path)
    with pytest.raises(FileNotFoundError, match=r"nox -s book -- quick"):
        site.build_site("quick", tmp_path)
    with pytest.raises(ValueError, match="mode must be one of"):
        site.build_site("medium", tmp_path)


def test_a_full_site_names_the_chapters_its_run_lacks(tiny_project, capsys):
    (tiny_project / "book" / "ch02_more.py").write_text("# %%\n")
    nbs = site.notebooks_dir("smoke", tiny_project)
    full = site.notebooks_dir("full", tiny_project)
    full.parent.mkdir(parents=True, exist_ok=True)
    shutil.copytree(nbs, full)
    shutil.copytree(nbs.parent / "ch1", full.parent / "ch1")
    index = site.build_site("full", tiny_project)
    assert "`ch02_more`: not in this run" in (index.parent.parent / "site-src" /
                                               "index.md").read_text()
    assert "ch02" in capsys.readouterr().err
    with pytest.raises(FileNotFoundError, match=r"ch02_more"):
        site.build_site("smoke", tiny_project)


def test_a_saved_paths_value_shows_nothing_in_a_notebook(tmp_path):
    from IPython.core.interactiveshell import InteractiveShell
    from IPython.utils.capture import capture_output

    from replica.book.figures import SavedPath
    shell = InteractiveShell.instance()
    shell.user_ns["saved"] = SavedPath(tmp_path / "ch3" / "tab3.1.csv")
    shell.user_ns["plain"] = tmp_path / "ch3" / "tab3.1.csv"
    with capture_output() as shown:
        shell.run_cell("saved")
    assert str(tmp_path) not in shown.stdout and not shown.outputs
    with capture_output() as control:
        shell.run_cell("plain")
    assert str(tmp_path) in control.stdout            # a plain path would be printed
    assert isinstance(shell.user_ns["saved"], type(tmp_path))
