"""Sessions: tests, reproduce, book, bench, lint.

    nox -s tests                                  # unit tests + smoke run of every notebook
    nox -s reproduce -- [smoke|quick|full] [ch03 ...]   # regenerate the book (default: full)
    nox -s book -- [smoke|quick|full] [--check]   # offline HTML site of the executed book
    nox -s bench                                  # speed figures (never asserted as times)
    nox -s cell-equivalence                       # a changed cell against the reference cell
    nox -s lint                                   # ruff
    nox -s lock                                   # rewrite constraints.txt from a fresh resolve

Every session installs under ``constraints.txt``: the version of every package the project's
extras pull in, its dependencies' dependencies included, so that a fresh machine gets the
environment the committed results were computed in, not the newest releases.
"""

import os
import re
import shutil
from pathlib import Path

import nox

nox.options.sessions = ["tests"]
nox.options.reuse_existing_virtualenvs = True
PYTHON = "3.11"
#: the lock: ``name==version`` of every package the extras install (``nox -s lock`` writes it)
LOCK = "constraints.txt"
#: every extra, which the lock covers
EXTRAS = "test,book,site,bench,rl,dev"


def _install(session, *args: str) -> None:
    """``pip install`` under the lock."""
    session.install("-c", LOCK, *args)


@nox.session(python=PYTHON)
def tests(session):
    """The test suite, including a smoke execution of every chapter notebook, the
    Stable-Baselines3 runs on the gymnasium environments (extra ``rl``) and the book site's
    build and browser checks (extra ``site``). The test files run in parallel, one process
    per core (pytest-xdist; the tests of one file share a process, so the chapter notebooks,
    which write one mode's figures and ledger, run one after the other); arguments after
    ``--`` replace that default (``nox -s tests -- -n 0 -x`` runs serially)."""
    _install(session, "-e", ".[test,rl,site]")
    args = session.posargs or ["-n", "auto", "--dist", "loadfile"]
    session.run("python", "-m", "pytest", *args)


@nox.session(python=PYTHON)
def reproduce(session):
    """Execute the chapter notebooks and rebuild the claims ledger.

    Arguments after ``--``: an optional mode (smoke, quick, full; default full) and chapters
    (ch03 ...; default all). Full runs write figures/, figures/claims.csv, REPRODUCTION.md.
    The beyond-the-thesis chapter's deep learners need the ``rl`` extra.
    """
    _install(session, "-e", ".[book,rl]")
    session.run("python", "-m", "replica.book.reproduce", *session.posargs,
                env={"REPLICA_PROJECT_ROOT": os.getcwd()})


def _pins(*names: str, extra: str | None = None) -> list[str]:
    """The pinned requirements of pyproject.toml: the named core dependencies and an extra."""
    import tomllib

    project = tomllib.loads(Path("pyproject.toml").read_text())["project"]
    core = [r for r in project["dependencies"] if r.split("==")[0] in names]
    return core + (project["optional-dependencies"][extra] if extra else [])


@nox.session(python=PYTHON)
def book(session):
    """Build the offline HTML book (Sphinx + myst-nb) from executed notebooks: build/site/.

    Arguments after ``--``: the mode (default full) and ``--check``. Full builds from the
    committed full run's notebooks (``figures/notebooks/``) and executes nothing; smoke and
    quick execute that mode first (``--no-run``: use the last run's notebooks). ``--check``
    opens every page in headless Chromium and checks what a reader sees (screenshots go to
    build/site-screenshots/); it needs Debian's chromium and chromium-driver, and installs
    nothing itself: it stops with the command that installs them.
    """
    args = list(session.posargs)
    check = "--check" in args
    no_run = "--no-run" in args
    args = [a for a in args if a not in ("--check", "--no-run")]
    mode = args[0] if args else "full"
    if mode not in ("smoke", "quick", "full") or len(args) > 1:
        session.error(f"usage: nox -s book -- [smoke|quick|full] [--check] [--no-run], got "
                      f"{session.posargs}")
    if mode != "full" and not no_run:
        _install(session, "-e", ".[book]")
        session.run("python", "-m", "replica.book.reproduce", mode,
                    env={"REPLICA_PROJECT_ROOT": os.getcwd()})
    else:
        # the site needs the ledger and the site tools only, not the simulation stack
        _install(session, "--no-deps", "-e", ".")
        pins = _pins("pandas", "gymnasium", extra="site")
        # the MathJax package is its static files; its Jupyter server plugin is not needed
        mathjax = [p for p in pins if p.startswith("jupyter-server-mathjax")]
        _install(session, *[p for p in pins if p not in mathjax])
        _install(session, "--no-deps", *mathjax)
    if check and not (shutil.which("chromium") and shutil.which("chromedriver")):
        session.error("--check needs the system packages chromium and chromium-driver; "
                      "install them first (Debian/Ubuntu: sudo apt-get install chromium "
                      "chromium-driver)")
    session.run("python", "-m", "replica.book.site", mode, *(["--check"] if check else []),
                env={"REPLICA_PROJECT_ROOT": os.getcwd()})


@nox.session(python=PYTHON)
def bench(session):
    """Speed figures: the SOM kernel against MiniSom, the chapter 3 Q-learning runs, the
    simulated cell against bare MuJoCo steps, and the Dask runs from one worker to two."""
    _install(session, "-e", ".[bench]")
    session.run("python", "benchmarks/bench_som.py", *session.posargs)
    session.run("python", "benchmarks/bench_qlearning.py")
    session.run("python", "benchmarks/bench_zebra.py")
    session.run("python", "benchmarks/bench_dask.py")


@nox.session(python=PYTHON, name="cell-equivalence")
def cell_equivalence(session):
    """Whether this tree's simulated cell behaves as the reference cell (by default the
    identified cell of commit 523925d, checked out under build/; ``-- --reference rigid`` the
    rigid grasp of ea65344): random success rates on 300 seeded starts per peg, the oracle,
    the readings at rest at fixed poses and 10,000 cycles of random motion; prints the
    comparison table and fails when a check does. Needs the repository's history; about 15
    minutes on 2 cores (arguments after ``--`` go to benchmarks/cell_equivalence.py)."""
    _install(session, "-e", ".")
    session.run("python", "benchmarks/cell_equivalence.py", *session.posargs)


@nox.session(python=PYTHON)
def lock(session):
    """Resolve every extra afresh, without the lock, and write what it installed to
    ``constraints.txt`` (local version labels such as torch's ``+cpu`` left out, so that the
    lock names releases of the package index). Run it after changing a pin in
    pyproject.toml; ``tests/test_lock.py`` checks that the two agree."""
    session.install("-e", f".[{EXTRAS}]")
    out = session.run("python", "-m", "pip", "freeze", "--exclude-editable", silent=True)
    lines = sorted({re.sub(r"\+[^=\s]+$", "", line.strip()) for line in out.splitlines()
                    if "==" in line}, key=str.lower)
    Path(LOCK).write_text(
        "# The lock: every package the extras install, at one version each. Written by\n"
        "# `nox -s lock`; every nox session installs under it.\n"
        + "\n".join(lines) + "\n")
    session.log(f"{LOCK}: {len(lines)} packages")


@nox.session(python=PYTHON)
def lint(session):
    """ruff over the package, tests, benchmarks and notebooks' sources."""
    _install(session, "ruff==0.17.7")
    session.run("ruff", "check", "src", "tests", "benchmarks", "noxfile.py")
