"""SOM training speed: replica's compiled kernel against SOM_PAK 3.1's ``vsom`` (or MiniSom).

Two cases, both in SOM_PAK mode (float32, the data taken in file order, two phases), each on
10,000 standard-normal vectors and one core:

1. ``thesis``: the chapter 5 feature map, a 6x4 hexagonal bubble map on 3-D data,
   150,000 + 1,500,000 steps (the thesis's run lengths, Sect. 5.2.3, with the alpha and radius
   of reference run A: 0.1 / 4, then 0.05 / 2);
2. ``large``: a 20x15 hexagonal bubble map on 10-D data, 100,000 + 1,000,000 steps
   (:func:`~replica.learning.som.default_phases`: 0.2 / 15, then 0.04 / 5).

SOM_PAK is compared when its C sources are at hand: point ``REPLICA_SOMPAK_SRC`` (or
``--sompak-src``) at a directory holding SOM_PAK 3.1's ``vsom.c``, ``som_rout.c`` and the rest;
``vsom`` is then built with ``gcc -O2`` (``--cflags``) into ``build/sompak/`` and run on the same
data and initial codebook files, one process per phase, with ``-v 0`` (no progress line).
Its computation is timed as the run's wall time less that of the same run with ``-rlen 0``,
which reads the data and codebook and writes the codebook but trains nothing (process start
and file I/O); both are best of ``--repeat``. replica is timed on arrays in memory (both phases
in one ``train`` call). Both codebooks are checked against each other phase by phase: replica's
phase 2 starts from vsom's phase 1 file, as vsom's does, and "max rel" is the largest
``|replica - vsom| / |vsom|`` (vsom writes 6 significant digits, so ~5e-6 is rounding alone).

Without the sources MiniSom is timed instead (``pip install 'replica[bench]'``): a shorter run
of its own ``train`` (its own decay rules, so not the same codebooks), scaled per step.
Prints a table; nothing is asserted.

    nox -s bench      # or: REPLICA_SOMPAK_SRC=/path/to/som_pak-3.1 python benchmarks/bench_som.py
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from replica.learning import read_cod
from replica.learning.som import SOM, Phase
from replica.learning.sompak import read_dat, write_cod, write_dat

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build"
VSOM_SOURCES = ("vsom.c", "som_rout.c", "lvq_pak.c", "fileio.c", "labels.c", "datafile.c",
                "version.c")
# SOM_PAK 3.1 defines its own getline(), which clashes with POSIX 2008's: ask for POSIX 2001.
PORTABILITY_FLAGS = ("-std=c99", "-D_POSIX_C_SOURCE=200112L", "-include", "strings.h")


@dataclass(frozen=True)
class Case:
    name: str
    xdim: int
    ydim: int
    dim: int
    phases: tuple[Phase, Phase]
    n_samples: int = 10_000
    topology: str = "hexa"
    neighborhood: str = "bubble"

    @property
    def steps(self) -> int:
        return sum(p.rlen for p in self.phases)


CASES = (
    Case("thesis 6x4 hexa, 3-D", 6, 4, 3, (Phase(150_000, 0.1, 4), Phase(1_500_000, 0.05, 2))),
    Case("large 20x15 hexa, 10-D", 20, 15, 10,
         (Phase(100_000, 0.2, 15), Phase(1_000_000, 0.04, 5))),
)


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def build_vsom(src: Path, cflags: str) -> Path:
    """Compile SOM_PAK's ``vsom`` from ``src`` into ``build/sompak/vsom``."""
    missing = [f for f in VSOM_SOURCES if not (src / f).is_file()]
    if missing:
        raise FileNotFoundError(f"{src} lacks SOM_PAK 3.1 sources {missing}")
    out = BUILD / "sompak" / "vsom"
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = ["gcc", *shlex.split(cflags), *PORTABILITY_FLAGS, "-o", str(out),
           *[str(src / f) for f in VSOM_SOURCES], "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"building vsom failed: {shlex.join(cmd)}\n{done.stderr}")
    return out


def case_files(case: Case, workdir: Path):
    """Write the case's data and initial codebook; return ``(X, init, data_path, init_path)``
    with ``X`` and ``init`` read back from the files, as vsom reads them."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(case.n_samples, case.dim))
    som = SOM(case.xdim, case.ydim, topology=case.topology, neighborhood=case.neighborhood,
              order="cyclic", dtype="float32", random_state=0).init_codebook(X)
    dat, cod = workdir / f"{case.xdim}x{case.ydim}.dat", workdir / f"{case.xdim}x{case.ydim}i.cod"
    write_dat(dat, X)
    write_cod(cod, som)
    return read_dat(dat)[0], read_cod(cod)[0].codebook_, dat, cod


def sompak_som(case: Case) -> SOM:
    return SOM(case.xdim, case.ydim, topology=case.topology, neighborhood=case.neighborhood,
               order="cyclic", dtype="float32")


def time_replica(case: Case, X, init, repeat):
    som = sompak_som(case)
    som.set_codebook(init).train(X[:10], [Phase(10, 0.1, 2)])  # compile or load the cache

    def run():
        som.set_codebook(init).train(X, list(case.phases))

    return best_of(run, repeat)


def time_vsom(vsom: Path, case: Case, dat: Path, cin: Path, workdir: Path, repeat):
    """``(computation, total, phase codebook paths)``: vsom's seconds for both phases."""
    total = io = 0.0
    paths = []
    for k, ph in enumerate(case.phases, start=1):
        cout = workdir / f"{case.xdim}x{case.ydim}p{k}.cod"

        def run(rlen, cin=cin, cout=cout, ph=ph):
            subprocess.run([str(vsom), "-v", "0", "-din", str(dat), "-cin", str(cin), "-cout",
                            str(cout), "-rlen", str(rlen), "-alpha", f"{ph.alpha:g}",
                            "-radius", f"{ph.radius:g}"], check=True, capture_output=True)

        io += best_of(lambda run=run: run(0), repeat)
        total += best_of(lambda run=run, ph=ph: run(ph.rlen), repeat)  # leaves cout trained
        paths.append(cout)
        cin = cout
    return total - io, total, paths


def max_rel_diff(case: Case, X, init, vsom_paths) -> float:
    """Largest ``|replica - vsom| / |vsom|`` over both phases, each from vsom's start file."""
    worst = 0.0
    start = init
    for ph, path in zip(case.phases, vsom_paths):
        expected = read_cod(path)[0].codebook_
        got = sompak_som(case).set_codebook(start).train(X, [ph]).codebook_
        scale = np.maximum(np.abs(expected), np.finfo(np.float32).tiny)
        worst = max(worst, float(np.max(np.abs(got - expected) / scale)))
        start = expected
    return worst


def time_minisom(case: Case, X, steps, repeat):
    """MiniSom seconds for the case's total steps, scaled from a ``steps``-step run."""
    from minisom import MiniSom

    steps = min(steps, case.steps)
    ph = case.phases[0]
    ms = MiniSom(case.xdim, case.ydim, case.dim, sigma=float(ph.radius), learning_rate=ph.alpha,
                 neighborhood_function="bubble", topology="hexagonal", random_seed=0)
    t = best_of(lambda: ms.train(X, steps), repeat)
    return t * case.steps / steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="best of this many runs (default 5)")
    ap.add_argument("--sompak-src", default=os.environ.get("REPLICA_SOMPAK_SRC"),
                    help="directory of SOM_PAK 3.1's C sources (default $REPLICA_SOMPAK_SRC)")
    ap.add_argument("--cflags", default="-O2", help="gcc flags for vsom (default -O2)")
    ap.add_argument("--minisom-steps", type=int, default=100_000,
                    help="MiniSom run length, scaled to the case's (default 100,000)")
    args = ap.parse_args()
    print(f"python {platform.python_version()} on {platform.machine()}, "
          f"{platform.processor() or 'cpu'}; best of {args.repeat}")
    workdir = BUILD / "bench_som"
    workdir.mkdir(parents=True, exist_ok=True)
    vsom = None
    if args.sompak_src:
        vsom = build_vsom(Path(args.sompak_src), args.cflags)
        print(f"SOM_PAK vsom built from {args.sompak_src} with gcc {args.cflags}")
    elif not _has_minisom():
        print("neither REPLICA_SOMPAK_SRC nor MiniSom (pip install 'replica[bench]'): "
              "replica's times only")
    rows = []
    for case in CASES:
        X, init, dat, cod = case_files(case, workdir)
        t_rep = time_replica(case, X, init, args.repeat)
        row = {"case": case.name, "steps": case.steps, "replica": t_rep}
        if vsom is not None:
            comp, total, paths = time_vsom(vsom, case, dat, cod, workdir, args.repeat)
            row.update(other="vsom", comp=comp, total=total,
                       rel=max_rel_diff(case, X, init, paths))
        elif _has_minisom():
            row.update(other="MiniSom", comp=time_minisom(case, X, args.minisom_steps, 1))
        rows.append(row)
    print_table(rows)


def _has_minisom():
    try:
        import minisom  # noqa: F401
    except ImportError:
        return False
    return True


def print_table(rows):
    other = next((r["other"] for r in rows if "other" in r), None)
    head = f"{'case':<24} {'steps':>10} {'replica s':>10}"
    if other == "vsom":
        head += f" {'vsom s':>8} {'+ I/O s':>8} {'ratio':>6} {'ratio+I/O':>9} {'max rel':>8}"
    elif other == "MiniSom":
        head += f" {'MiniSom s':>10} {'ratio':>6}"
    print(head)
    for r in rows:
        line = f"{r['case']:<24} {r['steps']:>10,} {r['replica']:>10.3f}"
        if other == "vsom":
            line += (f" {r['comp']:>8.3f} {r['total']:>8.3f} {r['comp'] / r['replica']:>5.1f}x"
                     f" {r['total'] / r['replica']:>8.1f}x {r['rel']:>8.1e}")
        elif other == "MiniSom":
            line += f" {r['comp']:>10.1f} {r['comp'] / r['replica']:>5.0f}x"
        print(line)
    if other == "vsom":
        print("vsom s: its computation (run less an -rlen 0 run); + I/O s: the whole run; "
              "ratio: vsom / replica")
    elif other == "MiniSom":
        print("MiniSom s: scaled from a shorter run, its own training rules; ratio: MiniSom / "
              "replica")


if __name__ == "__main__":
    main()
