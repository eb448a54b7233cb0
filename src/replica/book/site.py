"""The offline book site: the executed chapter notebooks as HTML pages, with an index generated
from the claims ledger, and the checks a reader's browser would make.

Usage (what ``nox -s book`` calls)::

    python -m replica.book.site [smoke|quick|full] [--check]

The site is built from the executed notebooks of a mode, ``figures/notebooks/`` for the
committed full run and ``build/<mode>/figures/notebooks/`` for smoke and quick runs (written by
``python -m replica.book.reproduce``). Nothing is executed here. Before a notebook goes into the
site it is checked and cleaned:

* a notebook that did not run to the end (an error output, or papermill's record of an
  exception) is refused, naming the cell that failed;
* stderr streams (progress bars, warnings) and widget outputs are dropped, so the page shows
  what the chapter computed and not how long it took.

The index page is the paper's abstract and results, generated from ``claims.csv`` and
``RUN.json`` of the same run (mode, seed, commit), so it cannot go stale. Math is rendered by a
MathJax served from the site itself (the ``jupyter-server-mathjax`` package), not a CDN.

``--check`` opens every page in headless Chromium (Debian's ``chromium`` and
``chromium-driver``, driven by Selenium) and asserts what a reader would see: one loaded image
per figure the chapter saved, no raw TeX left, no progress-bar text, no absolute path of the
build machine, every internal link resolving. A screenshot of each page goes to
``build/site-screenshots/``.
"""

from __future__ import annotations

import argparse
import base64
import json
import re
import shutil
import sys
from pathlib import Path

from replica._project import MODES, project_root
from replica.book.figures import ARTIFACT_KEY, figures_root, reader_output

__all__ = ["notebooks_dir", "clean_notebook", "NotebookNotFinished", "index_markdown",
           "build_site", "check_site", "SiteCheckFailed", "main"]

class NotebookNotFinished(RuntimeError):
    """An executed notebook that did not run to the end."""


class SiteCheckFailed(AssertionError):
    """A page of the built site fails a reader's check."""


def notebooks_dir(mode: str, root: Path | None = None) -> Path:
    """Where the executed notebooks of ``mode`` are kept (``<figures root>/notebooks``)."""
    return figures_root(mode, root) / "notebooks"


def clean_notebook(nb: dict, name: str = "notebook", figures: Path | None = None) -> dict:
    """A copy of an executed notebook (nbformat JSON as a dict) fit for the site: refused with
    :class:`NotebookNotFinished` if it did not finish; stderr streams and widget outputs
    dropped; the figures that :func:`replica.book.reproduce.keep_notebook` left out put back from
    ``figures`` (the figures root of the run)."""
    meta = nb.get("metadata", {}).get("papermill", {})
    for k, cell in enumerate(nb.get("cells", [])):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                raise NotebookNotFinished(
                    f"{name}: cell {k} failed ({out.get('ename')}: {out.get('evalue')}); the "
                    "site is built only from notebooks that ran to the end")
        status = cell.get("metadata", {}).get("papermill", {}).get("status")
        if cell.get("cell_type") == "code" and status not in (None, "completed"):
            raise NotebookNotFinished(f"{name}: cell {k} did not complete (papermill status "
                                      f"{status!r})")
    if meta.get("exception"):
        raise NotebookNotFinished(f"{name}: papermill recorded an exception in this run")
    out_nb = json.loads(json.dumps(nb))
    for cell in out_nb.get("cells", []):
        if cell.get("cell_type") != "code":
            continue
        tags = cell.setdefault("metadata", {}).setdefault("tags", [])
        if {"parameters", "injected-parameters"} & set(tags):
            tags.append("remove-cell")     # the run's mode and seed are printed below them
        kept = []
        for out in cell.get("outputs", []):
            out = reader_output(out)
            if out is None:
                continue
            data = out.get("data", {})
            art = out.get("metadata", {}).get(ARTIFACT_KEY)
            if art and "image/png" not in data:
                png = Path(figures or ".") / art
                if figures is None or not png.is_file():
                    raise FileNotFoundError(f"{name}: the figure {art} it shows is not under "
                                            f"{figures}")
                data["image/png"] = base64.b64encode(png.read_bytes()).decode("ascii")
                data.pop("text/plain", None)
                data.pop("text/markdown", None)     # the kept notebook's link to the PNG
            kept.append(out)
        cell["outputs"] = kept
    out_nb.get("metadata", {}).pop("widgets", None)
    return out_nb


def _chapter_title(nb: dict, fallback: str) -> str:
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "markdown":
            text = "".join(cell.get("source", []))
            m = re.search(r"^#\s+(.+)$", text, re.M)
            if m:
                return m.group(1).strip()
    return fallback


def index_markdown(froot: Path, pages: dict[str, str], missing=()) -> str:
    """The index page: what the replica is, the run it shows (mode, seed, commit per
    notebook, from ``RUN.json``), the results per chapter from ``claims.csv`` (what was
    reproduced, what deviates and why), links to each chapter page (``pages``: file stem ->
    title) and the chapters ``missing`` from the run."""
    import pandas as pd

    from replica.book.claims import results_paragraph, run_statement, summary_markdown
    froot = Path(froot)
    out = ["# replica: Cervera (1997) reproduced", "",
           "A reproducible replication of Enric Cervera's 1997 PhD thesis *Perception-Based "
           "Learning for Fine Motion Planning in Robot Manipulation* (Universitat Jaume I). "
           "The thesis teaches a robot to insert pegs into tight holes under position "
           "uncertainty from force sensing alone: a self-organizing map turns filtered wrist "
           "torques into discrete features and Q-learning learns which compliant motion to "
           "make in each state. Every figure and table is regenerated by the chapter "
           "notebooks below; every quantitative claim of the thesis stands beside the "
           "replica's value with a computed verdict.", ""]
    out += ["## Chapters", ""]
    for stem, title in pages.items():
        out.append(f"- [{title}]({stem}.ipynb)")
    for stem in missing:
        out.append(f"- `{stem}`: not in this run (its executed notebook is still to be made: "
                   f"`nox -s reproduce -- full {stem[:4]}`)")
    out.append("")
    out += ["## The run shown here", "", *run_statement(froot)[2:]]
    claims_csv = froot / "claims.csv"
    if claims_csv.exists():
        ledger = pd.read_csv(claims_csv, dtype=str, keep_default_na=False)
        out += ["## Results", "", *results_paragraph(ledger), "", "## Claims by chapter", "",
                summary_markdown(ledger), ""]
        dev = ledger[ledger["verdict"].isin(["deviates", "inconclusive"])
                     & (ledger.get("tier", "") == "experiment")]
        if len(dev):
            out += ["## What deviates and why", "",
                    "Claims that share one explanation are listed together.", ""]
            for note, group in dev.groupby("note", sort=False):
                if len(group) == 1:
                    r = group.iloc[0]
                    out.append(f"- **{r['id']}** ({r['quantity']}; thesis {r['thesis']}, "
                               f"replica {r['replica']}): {note}")
                else:
                    ids = ", ".join(group["id"])
                    out.append(f"- **{ids}** ({len(group)} claims): {note}")
            out.append("")
        out += ["The full table of claims with notes is in `figures/claims.csv` and "
                "`REPRODUCTION.md` of the project, and at the end of each chapter page.", ""]
    else:
        out += ["No claims ledger (`claims.csv`) beside these notebooks.", ""]
    return "\n".join(out)


_CONF = '''"""Sphinx configuration of the offline book site (generated by replica.book.site)."""
project = "replica"
author = "the replica authors"
copyright = "the replica authors"
extensions = ["myst_nb"]
nb_execution_mode = "off"
nb_output_stderr = "remove"
nb_remove_code_source = False
myst_enable_extensions = ["dollarmath", "amsmath"]
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_title = "replica: Cervera (1997) reproduced"
html_static_path = ["_static"]
html_css_files = ["replica.css"]
html_theme_options = {"page_width": "1180px", "body_max_width": "none"}
# MathJax 2 served from this site (no CDN)
mathjax_path = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full"
mathjax2_config = {"tex2jax": {"inlineMath": [["\\\\(", "\\\\)"]],
                               "displayMath": [["\\\\[", "\\\\]"]],
                               "processEscapes": True,
                               # myst-nb marks a notebook's section tex2jax_ignore and its
                               # math spans "math": process those (MathJax 3's setting)
                               "processClass": "tex2jax_process|mathjax_process|math|"
                                               "output_area",
                               "ignoreClass": "tex2jax_ignore|mathjax_ignore"},
                    # the bundled MathJax carries the STIX-Web fonts only
                    "HTML-CSS": {"availableFonts": ["STIX-Web"], "preferredFont": "STIX-Web",
                                 "webFont": "STIX-Web", "imageFont": None}}
'''

_CSS = """
div.body { max-width: none; }
div.cell_output img { max-width: 100%; height: auto; }
table.replica-table { border-collapse: collapse; font-size: 0.85em; }
table.replica-table td, table.replica-table th { padding: 2px 6px; border-bottom: 1px solid #ddd; }
div.cell_output { overflow-x: auto; }
"""


def _mathjax_dir() -> Path:
    """The MathJax files of the ``jupyter-server-mathjax`` package (found, not imported: its
    Jupyter server plugin is not needed)."""
    import importlib.util
    spec = importlib.util.find_spec("jupyter_server_mathjax")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("the site serves MathJax itself: pip install 'replica[site]' "
                          "(jupyter-server-mathjax)")
    static = Path(list(spec.submodule_search_locations)[0]) / "static"
    if not (static / "MathJax.js").is_file():
        raise ImportError(f"jupyter-server-mathjax has no MathJax.js under {static}")
    return static


def build_site(mode: str = "full", root: Path | None = None, out: Path | None = None) -> Path:
    """Build the HTML site of ``mode``'s executed notebooks into ``out`` (default
    ``build/site``); returns the path of its ``index.html``."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    root = root or project_root()
    src_nbs = notebooks_dir(mode, root)
    from replica.book.reproduce import chapters
    sources = [p.stem for p in chapters(root).values()]
    missing = [s for s in sources if not (src_nbs / f"{s}.ipynb").is_file()]
    # the committed full run may lack a chapter whose run is still to be made (it is named
    # on the index page); a smoke or quick site is built right after its run, whole
    if missing and (mode != "full" or len(missing) == len(sources)):
        hint = ("the committed full run has none: run 'nox -s reproduce' (hours)"
                if mode == "full" else f"run 'nox -s book -- {mode}' (it executes them)")
        raise FileNotFoundError(f"no executed notebook in {src_nbs} for {missing}; {hint}")
    if missing:
        print(f"warning: the full run has no executed notebook for {missing}; the site leaves "
              "them out (run 'nox -s reproduce -- full "
              + " ".join(m[:4] for m in missing) + "')", file=sys.stderr)
    out = Path(out) if out is not None else root / "build" / "site"
    work = root / "build" / "site-src"
    shutil.rmtree(work, ignore_errors=True)
    (work / "_static").mkdir(parents=True)
    pages = {}
    for stem in [s for s in sources if s not in missing]:
        nb = json.loads((src_nbs / f"{stem}.ipynb").read_text())
        clean = clean_notebook(nb, f"{stem}.ipynb", figures_root(mode, root))
        (work / f"{stem}.ipynb").write_text(json.dumps(clean, indent=1))
        pages[stem] = _chapter_title(nb, stem)
    froot = figures_root(mode, root)
    index = index_markdown(froot, pages, missing)
    about = root / "book" / "about.md"
    if about.is_file():
        index += "\n" + about.read_text()
    index += "\n```{toctree}\n:hidden:\n\n" + "\n".join(pages) + "\n```\n"
    (work / "index.md").write_text(index)
    (work / "conf.py").write_text(_CONF)
    (work / "_static" / "replica.css").write_text(_CSS)
    shutil.copytree(_mathjax_dir(), work / "_static" / "mathjax")
    from sphinx.cmd.build import build_main
    shutil.rmtree(out, ignore_errors=True)
    rc = build_main(["-q", "-b", "html", str(work), str(out)])
    if rc != 0:
        raise RuntimeError(f"sphinx-build failed with status {rc} (sources in {work})")
    return out / "index.html"


# ---------------------------------------------------------------------------- checks
_CHROMIUM = ("/usr/bin/chromium", "/usr/bin/chromium-browser")
_CHROMEDRIVER = ("/usr/bin/chromedriver",)


def _browser():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError as exc:
        raise ImportError("the browser checks need selenium: pip install 'replica[site]'") \
            from exc
    binary = next((p for p in _CHROMIUM if Path(p).exists()), None)
    driver = next((p for p in _CHROMEDRIVER if Path(p).exists()), None)
    if binary is None or driver is None:
        raise FileNotFoundError("the browser checks need Debian's chromium and chromium-driver "
                                "(sudo apt-get install chromium chromium-driver)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = binary
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--window-size=1280,1600"):
        opts.add_argument(flag)
    return webdriver.Chrome(service=Service(driver), options=opts)


def _expected_images(nb: dict) -> int:
    """Images a page must show: the PNG outputs of its notebook (every saved figure is shown
    from its PNG)."""
    return sum(1 for c in nb.get("cells", []) for o in c.get("outputs", [])
               if "image/png" in o.get("data", {}))


_PROGRESS = re.compile(r"\d+%\|[^|]*\|\s*\d+/\d+|it/s\]|s/it\]")


#: run logistics a reader should not see: a local server's address (a Dask dashboard) and the
#: cache's run log
_LOGISTICS = (re.compile(r"127\.0\.0\.1|localhost:\d+"),
              re.compile(r"run_[A-Za-z0-9_+]+_s\d+\.csv"))


def check_site(site: Path, root: Path | None = None, screenshots: Path | None = None,
               mode: str = "full") -> list[dict]:
    """Open every page of a built site in headless Chromium and check it as a reader would;
    returns one row per page (images found and loaded, links checked). Raises
    :class:`SiteCheckFailed` naming the page and the fault."""
    root = root or project_root()
    site = Path(site)
    shots = Path(screenshots) if screenshots is not None else root / "build" / \
        "site-screenshots"
    shots.mkdir(parents=True, exist_ok=True)
    pages = sorted(site.glob("ch[0-9][0-9]_*.html"))
    if not pages:
        raise SiteCheckFailed(f"no chapter pages in {site}")
    src_nbs = notebooks_dir(mode, root)
    home = str(Path.home())
    machine_paths = {str(root.resolve()), home} - {"/"}
    rows = []
    drv = _browser()
    try:
        for page in [site / "index.html", *pages]:
            drv.get(page.resolve().as_uri())
            drv.set_script_timeout(30)
            drv.execute_async_script(
                "const done = arguments[arguments.length - 1];"
                "const math = document.querySelector('.math, script[src*=MathJax]');"
                "let waited = 0;"
                "(function wait() {"
                "  if (window.MathJax && MathJax.Hub && MathJax.Hub.Queue) {"
                "    MathJax.Hub.Queue(() => done(true));"
                "  } else if (!math || waited > 15000) { done(false); }"
                "  else { waited += 100; setTimeout(wait, 100); }"
                "})();")
            imgs = drv.execute_script(
                "return Array.from(document.images).map(i => [i.src, i.complete, "
                "i.naturalWidth]);")
            text = drv.execute_script("return document.body.innerText;")
            hrefs = drv.execute_script(
                "return Array.from(document.querySelectorAll('a[href]')).map(a => "
                "a.getAttribute('href'));")
            drv.save_screenshot(str(shots / f"{page.stem}.png"))
            name = page.name
            broken = [s for s, ok, w in imgs if not ok or not w]
            if broken:
                raise SiteCheckFailed(f"{name}: {len(broken)} image(s) did not load: "
                                      f"{broken[:3]}")
            if page.stem != "index":
                nb = json.loads((src_nbs / f"{page.stem}.ipynb").read_text())
                want = _expected_images(nb)
                content = [s for s, _, _ in imgs if "_images/" in s or s.startswith("data:")]
                if len(content) < want:
                    raise SiteCheckFailed(f"{name}: {len(content)} figure images on the page, "
                                          f"{want} in the notebook")
            for raw in ("\\(", "\\)", "$$", "\\[", "\\begin{"):
                if raw in text:
                    k = text.index(raw)
                    raise SiteCheckFailed(f"{name}: raw TeX {raw!r} left in the text: "
                                          f"...{text[max(0, k - 60):k + 60]!r}...")
            m = _PROGRESS.search(text)
            if m:
                raise SiteCheckFailed(f"{name}: progress-bar text on the page: {m.group(0)!r}")
            for leak in _LOGISTICS:
                m = leak.search(text)
                if m:
                    k = m.start()
                    raise SiteCheckFailed(f"{name}: run logistics on the page ({m.group(0)!r}): "
                                          f"...{text[max(0, k - 60):k + 80]!r}...")
            shown = [s for s, _, _ in imgs if "_images/" in s or s.startswith("data:")]
            twice = sorted({s for s in shown if shown.count(s) > 1})
            if twice:
                raise SiteCheckFailed(f"{name}: {len(twice)} figure(s) shown more than once: "
                                      f"{[t[:80] for t in twice[:3]]}")
            wide = drv.execute_script(
                "const body = document.querySelector('div.body') || document.body;"
                "const limit = body.getBoundingClientRect().right + 2;"
                "function scrolls(e) {"
                "  for (let a = e.parentElement; a && a !== body; a = a.parentElement) {"
                "    const x = getComputedStyle(a).overflowX;"
                "    if (x === 'auto' || x === 'scroll' || x === 'hidden') return true; }"
                "  return false; }"
                "return Array.from(body.querySelectorAll('img, table, pre')).filter(e =>"
                "  e.getBoundingClientRect().right > limit && !scrolls(e)).length;")
            if wide:
                raise SiteCheckFailed(f"{name}: {wide} image(s), table(s) or code block(s) run "
                                      "past the page's content column")
            for p in machine_paths:
                if p and p in text:
                    k = text.index(p)
                    raise SiteCheckFailed(f"{name}: the build machine's path {p!r} is on the "
                                          f"page: ...{text[max(0, k - 60):k + 80]!r}...")
            bad_links = []
            for h in hrefs:
                if re.match(r"^[a-z]+:", h) or h.startswith("#"):
                    continue
                target = h.split("#")[0]
                if target and not (page.parent / target).resolve().exists():
                    bad_links.append(h)
            if bad_links:
                raise SiteCheckFailed(f"{name}: links that do not resolve: {bad_links[:5]}")
            rows.append({"page": name, "images": len(imgs), "links": len(hrefs)})
    finally:
        drv.quit()
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m replica.book.site", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", nargs="?", default="full", choices=MODES)
    parser.add_argument("--check", action="store_true",
                        help="open every page in headless Chromium and check it")
    ns = parser.parse_args(argv)
    try:
        index = build_site(ns.mode)
    except (FileNotFoundError, NotebookNotFinished) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"book site: {index}")
    if ns.check:
        for r in check_site(index.parent, mode=ns.mode):
            print(f"  {r['page']}: {r['images']} images, {r['links']} links: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
