"""Sessions: tests, reproduce, book, bench, lint.

    nox -s tests                                  # unit tests + smoke run of every notebook
    nox -s reproduce -- [smoke|quick|full] [ch03 ...]   # regenerate the book (default: full)
    nox -s book -- [smoke|quick|full]             # offline HTML site of the executed book
    nox -s bench                                  # speed figures (never asserted as times)
    nox -s lint                                   # ruff
"""

import os
import shutil
from pathlib import Path

import nox

nox.options.sessions = ["tests"]
nox.options.reuse_existing_virtualenvs = True
PYTHON = "3.11"


@nox.session(python=PYTHON)
def tests(session):
    """The test suite, including a smoke execution of every chapter notebook and the
    Stable-Baselines3 runs on the gymnasium environments (extra ``rl``)."""
    session.install("-e", ".[test,rl]")
    session.run("python", "-m", "pytest", *session.posargs)


@nox.session(python=PYTHON)
def reproduce(session):
    """Execute the chapter notebooks and rebuild the claims ledger.

    Arguments after ``--``: an optional mode (smoke, quick, full; default full) and chapters
    (ch03 ...; default all). Full runs write figures/, figures/claims.csv, REPRODUCTION.md.
    """
    session.install("-e", ".[book]")
    session.run("python", "-m", "replica.reproduce", *session.posargs,
                env={"REPLICA_PROJECT_ROOT": os.getcwd()})


@nox.session(python=PYTHON)
def book(session):
    """Build the offline HTML book (Sphinx + myst-nb) from the executed notebooks.

    Argument after ``--``: the mode whose executed notebooks to use (default full). They come
    from ``nox -s reproduce -- <mode>``, which this session never starts by itself (a full run
    takes hours); a notebook missing from ``build/book/<mode>/`` is an error. Only notebooks
    that ran to the end are there (runs are staged). Output: build/site/.
    """
    mode = session.posargs[0] if session.posargs else "full"
    if mode not in ("smoke", "quick", "full"):
        session.error(f"mode must be smoke, quick or full, got {mode!r}")
    executed = Path("build") / "book" / mode
    sources = sorted(p.stem for p in Path("book").glob("ch[0-9][0-9]_*.py"))
    missing = [name for name in sources if not (executed / f"{name}.ipynb").exists()]
    if missing:
        session.error(f"no executed notebook in {executed} for {missing}: run "
                      f"'nox -s reproduce -- {mode}' first (full takes hours; quick minutes)")
    session.install("-e", ".[book,site]")
    src = Path("build") / "site-src"
    shutil.rmtree(src, ignore_errors=True)
    src.mkdir(parents=True)
    for f in ("index.md", "conf.py"):
        shutil.copy(Path("book") / f, src / f)
    for nb in executed.glob("ch*.ipynb"):
        shutil.copy(nb, src / nb.name)
    session.run("sphinx-build", "-q", "-b", "html", str(src), "build/site")
    session.log(f"book site: {Path('build/site/index.html').resolve()}")


@nox.session(python=PYTHON)
def bench(session):
    """Speed figures: the SOM kernel against MiniSom, and the chapter 3 Q-learning runs."""
    session.install("-e", ".[bench]")
    session.run("python", "benchmarks/bench_som.py", *session.posargs)
    session.run("python", "benchmarks/bench_qlearning.py")
    session.run("python", "benchmarks/bench_zebra.py")


@nox.session(python=PYTHON)
def lint(session):
    """ruff over the package, tests, benchmarks and notebooks' sources."""
    session.install("ruff==0.17.7")
    session.run("ruff", "check", "src", "tests", "benchmarks", "noxfile.py")
