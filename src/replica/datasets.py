"""The benchmark problems of the thesis, Sect. 3.2.3 (synthetic) and Sect. 3.2.4 (real data).

Synthetic (Sect. 3.2.3, Table 3.1, Fig. 3.2)
    :func:`kohonen_two_class` draws the two-class Gaussian problem of Kohonen et al. (1988):
    equal priors, class 0 ~ N(0, I_d); class 1 ~ N(mu, 4 I_d) with mu = (2.32, 0, ..., 0) in the
    "easy" test and mu = 0 in the "hard" test. :func:`bayes_error` computes the exact Bayes error
    (the "Theory" column of Table 3.1) from the quadratic Bayes boundary and the (noncentral)
    chi-square distribution; :func:`bayes_boundaries_1d` gives the two optimal boundary points of
    the 1-D case drawn in Fig. 3.2; :func:`kohonen_params` gives the class parameters.

Real data (Sect. 3.2.4, CMU connectionist benchmark collection, UCI "Connectionist Bench")
    :func:`load_sonar` (Gorman & Sejnowski 1988, mines vs. rocks, the fixed "aspect-angle
    dependent" 104/104 split marked by ``*`` in ``sonar.mines`` / ``sonar.rocks``) and
    :func:`load_vowel` (Deterding vowels, Robinson's 528/462 speaker split, from Turney's
    ``vowel-context.data``).

Data files are looked up, per file, in this order (the first directory holding the file wins):

1. the ``data_dir`` argument,
2. the environment variable ``$REPLICA_DATA``,
3. ``data/`` relative to the current working directory,
4. ``../shared/data`` relative to the current working directory.

Each directory is laid out as ``<dir>/sonar/sonar.mines``, ``<dir>/vowel/vowel-context.data`` and
so on (the relative paths in :data:`DATA_FILES`). Every file found is checked against its sha256;
a mismatch raises :class:`ValueError` (a local file is never deleted). When no directory holds the
file it is downloaded from the UCI Machine Learning Repository into ``<root>/<name>/``, where
``<root>`` is the ``data_dir`` argument when given, else ``$REPLICA_DATA`` when set, else ``data/``
under the current working directory. A download whose sha256 does not match is deleted and
raises :class:`ValueError`; a failed download raises :class:`FileNotFoundError` listing the
places searched and the URL. Nothing is read or downloaded at import time.
"""

from __future__ import annotations

import hashlib
import http.client
import logging
import os
import re
import urllib.error
import urllib.request
from dataclasses import dataclass
from numbers import Integral
from os import PathLike
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy import stats

from replica._project import file_sha256
from replica._validation import check_random_state

__all__ = [
    "DATA_FILES",
    "KohonenParams",
    "SonarData",
    "VowelData",
    "bayes_boundaries_1d",
    "bayes_error",
    "fetch_file",
    "kohonen_params",
    "kohonen_two_class",
    "load_sonar",
    "load_vowel",
]

_log = logging.getLogger(__name__)

# --------------------------------------------------------------------------------------------
# Synthetic problem (Sect. 3.2.3)
# --------------------------------------------------------------------------------------------

#: First coordinate of the class-1 mean in the "easy" problem (Kohonen et al. 1988).
EASY_SHIFT = 2.32
_PROBLEMS = ("easy", "hard")


class KohonenParams(NamedTuple):
    """Class parameters of the two-class problem: means (shape ``(d,)``) and standard deviations.

    Class ``k`` is ``N(mean_k, scale_k**2 * I_d)``; the priors are equal.
    """

    mean0: np.ndarray
    scale0: float
    mean1: np.ndarray
    scale1: float


def _check_problem(problem) -> str:
    if not isinstance(problem, str) or problem not in _PROBLEMS:
        raise ValueError(f"problem must be 'easy' or 'hard', got {problem!r}")
    return problem


def _check_positive_int(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def kohonen_params(problem: str, d: int = 1) -> KohonenParams:
    """The class means and standard deviations of the ``problem`` ("easy" or "hard") in ``d``-D.

    Class 0 is ``N(0, I_d)``; class 1 is ``N(mu, 4 I_d)`` (standard deviation 2) with
    ``mu = (2.32, 0, ..., 0)`` for "easy" and ``mu = 0`` for "hard".
    """
    problem = _check_problem(problem)
    d = _check_positive_int(d, "d")
    mu = np.zeros(d)
    if problem == "easy":
        mu[0] = EASY_SHIFT
    return KohonenParams(mean0=np.zeros(d), scale0=1.0, mean1=mu, scale1=2.0)


def kohonen_two_class(problem: str, d: int, n_per_class: int,
                      random_state=None) -> tuple[np.ndarray, np.ndarray]:
    """Draw ``n_per_class`` samples of each class of the Kohonen et al. (1988) problem.

    Parameters
    ----------
    problem : {"easy", "hard"}
        "easy": class 0 ~ N(0, I_d), class 1 ~ N(mu, 4 I_d), mu = (2.32, 0, ..., 0).
        "hard": class 0 ~ N(0, I_d), class 1 ~ N(0, 4 I_d).
    d : int
        Dimension (the thesis uses 2, 4 and 6).
    n_per_class : int
        Samples per class (the thesis uses 2000 for training and 2000 for testing).
    random_state : int, numpy.random.Generator or None
        Seed or generator. Class 0 is drawn first (``n_per_class * d`` standard normals), then
        class 1, so the same seed gives the same data.

    Returns
    -------
    X : ndarray of shape (2 * n_per_class, d), float64
    y : ndarray of shape (2 * n_per_class,), int64
        **Not shuffled**: the first ``n_per_class`` rows are class 0, the rest class 1. Shuffle
        (or draw the order from your own generator) where presentation order matters.
    """
    params = kohonen_params(problem, _check_positive_int(d, "d"))
    n = _check_positive_int(n_per_class, "n_per_class")
    rng = check_random_state(random_state)
    X0 = params.mean0 + params.scale0 * rng.standard_normal((n, params.mean0.size))
    X1 = params.mean1 + params.scale1 * rng.standard_normal((n, params.mean1.size))
    X = np.concatenate([X0, X1]).astype(np.float64, copy=False)
    y = np.repeat(np.array([0, 1], dtype=np.int64), n)
    return X, y


def _boundary_radius2(mu2: float, d: int) -> float:
    # Class 0 wins iff log p0(x) > log p1(x)
    #   <=> -|x|^2/2 > -d ln 2 - |x - mu|^2/8
    #   <=> 3|x|^2 + 2 x.mu < 8 d ln 2 + |mu|^2
    #   <=> |x + mu/3|^2 < (8 d ln 2 + |mu|^2)/3 + |mu|^2/9 = (8 d ln 2 + 4|mu|^2/3)/3 = R^2.
    return (8.0 * d * np.log(2.0) + 4.0 * mu2 / 3.0) / 3.0


def bayes_error(problem: str, d: int) -> float:
    """Exact Bayes error (a probability in [0, 1]) of the ``problem`` in ``d`` dimensions.

    With equal priors the Bayes rule picks class 0 inside the ball ``|x + mu/3|^2 < R^2``,
    ``R^2 = (8 d ln 2 + 4 |mu|^2 / 3) / 3`` (comparing the log-densities; the boundary is a
    sphere because the covariances are multiples of the identity). Under class 0,
    ``x + mu/3 ~ N(mu/3, I)``, so ``|x + mu/3|^2`` is noncentral chi-square with ``d`` degrees of
    freedom and noncentrality ``|mu|^2/9``; under class 1, ``x + mu/3 = 4 mu/3 + 2 z``, so
    ``|x + mu/3|^2 / 4`` is noncentral chi-square with noncentrality ``4 |mu|^2 / 9``. Hence::

        error = P0(|x + mu/3|^2 >= R^2) / 2 + P1(|x + mu/3|^2 < R^2) / 2.

    For "hard" (``mu = 0``) both are central chi-square. Values for d = 2, 4, 6: easy 16.453 %,
    11.597 %, 8.395 %; hard 26.377 %, 17.644 %, 12.441 % (Table 3.1 prints 16.4, 11.6, 8.4 and
    26.4, 17.6, 12.4).
    """
    params = kohonen_params(problem, d)
    d = params.mean0.size
    mu2 = float(params.mean1 @ params.mean1)
    r2 = _boundary_radius2(mu2, d)
    if mu2 == 0.0:
        err0 = stats.chi2.sf(r2, d)
        err1 = stats.chi2.cdf(r2 / 4.0, d)
    else:
        err0 = stats.ncx2.sf(r2, d, mu2 / 9.0)
        err1 = stats.ncx2.cdf(r2 / 4.0, d, 4.0 * mu2 / 9.0)
    return float(np.clip(0.5 * (err0 + err1), 0.0, 1.0))


def bayes_boundaries_1d(problem: str) -> np.ndarray:
    """The two points (sorted) where the 1-D class densities of ``problem`` cross (Fig. 3.2).

    Class 0 (``N(0, 1)``) wins between them, class 1 (``N(mu, 4)``) outside. They solve
    ``3 x^2 + 2 mu x - (8 ln 2 + mu^2) = 0``, i.e. ``x = (-mu -/+ sqrt(4 mu^2 + 24 ln 2)) / 3``:
    about (-2.833, 1.286) for "easy" (mu = 2.32) and +/-1.360 for "hard" (mu = 0).
    """
    mu = float(kohonen_params(problem, 1).mean1[0])
    root = np.sqrt(4.0 * mu * mu + 24.0 * np.log(2.0))
    return np.array([(-mu - root) / 3.0, (-mu + root) / 3.0])


# --------------------------------------------------------------------------------------------
# Data files and their lookup
# --------------------------------------------------------------------------------------------

_UCI = "https://archive.ics.uci.edu/ml/machine-learning-databases/undocumented/connectionist-bench"

#: file name -> (path relative to a data directory, sha256, canonical URL). The hashes are those
#: of /work/shared/data/README.md. The derived ``sonar.aspect-angle-split.csv`` is not listed:
#: it is no part of the original distribution and the loaders do not need it.
DATA_FILES: dict[str, tuple[str, str, str]] = {
    "sonar.all-data": (
        "sonar/sonar.all-data",
        "e90434cdbf00fcf93ffa911fe447ae25606979658e60f1d32e155c3b5240234d",
        f"{_UCI}/sonar/sonar.all-data"),
    "sonar.mines": (
        "sonar/sonar.mines",
        "f90b24e99b922ac37ec5d043dd93f3e571813137e3f80039cecbfbdac6a483f3",
        f"{_UCI}/sonar/sonar.mines"),
    "sonar.rocks": (
        "sonar/sonar.rocks",
        "f79e789d9ccc291b7aebe6008dc50d74f25c123ecb6dc8f7f1fe2dcfb680ba4e",
        f"{_UCI}/sonar/sonar.rocks"),
    "sonar.names": (
        "sonar/sonar.names",
        "f3d650ae9772b1a5021d977fe9f8194259f3dddec1922128c8104cf1c4e7250f",
        f"{_UCI}/sonar/sonar.names"),
    "vowel-context.data": (
        "vowel/vowel-context.data",
        "1e5c40bdd0b6705c75586eb23f5d9c3078e9588f48bc5c2c98da219fe83fff29",
        f"{_UCI}/vowel/vowel-context.data"),
    "vowel-context.names": (
        "vowel/vowel-context.names",
        "f2ce9c17c72fc7bd8792a45cc942f2fc2e29e98b185aaa72989304768a79e683",
        f"{_UCI}/vowel/vowel-context.names"),
    "vowel.data": (
        "vowel/vowel.data",
        "434f9cd5e8e4bb2096cb12fecbbe098a98e325d31b48d60cf3ad760f06e62364",
        f"{_UCI}/vowel/vowel.data"),
    "vowel.names": (
        "vowel/vowel.names",
        "2fb66824a203cd68fc9334f9733516718f3c725cb6c7bb9939652ea05e147a8f",
        f"{_UCI}/vowel/vowel.names"),
    "vowel.tr-orig-order": (
        "vowel/vowel.tr-orig-order",
        "e97c1b6967b01df7b264e809fdabed21c9a1bc2f5de876674dd2e5903d66061d",
        f"{_UCI}/vowel/vowel.tr-orig-order"),
}

_ENV = "REPLICA_DATA"
_TIMEOUT_S = 60.0


def _env_dir() -> Path | None:
    value = os.environ.get(_ENV)
    return Path(value) if value else None


def _candidates(data_dir) -> list[tuple[str, Path | None]]:
    """(description, directory or None when not given) in lookup order."""
    cwd = Path.cwd()
    return [
        ("data_dir argument", None if data_dir is None else Path(data_dir)),
        (f"${_ENV}", _env_dir()),
        ("data/ under the working directory", cwd / "data"),
        ("../shared/data relative to the working directory", cwd / ".." / "shared" / "data"),
    ]


def _verify(path: Path, expected: str) -> None:
    actual = file_sha256(path)
    if actual != expected:
        raise ValueError(
            f"{path}: sha256 {actual} does not match the expected {expected}; the file is "
            f"corrupt or not the original. Replace it (or remove it to have it downloaded).")


def _download(url: str, target: Path, expected: str) -> None:
    """Download ``url`` to ``target`` via a ``.part`` file, checking the sha256 before renaming."""
    target.parent.mkdir(parents=True, exist_ok=True)
    part = target.with_name(target.name + ".part")
    h = hashlib.sha256()
    try:
        with urllib.request.urlopen(url, timeout=_TIMEOUT_S) as resp, open(part, "wb") as out:
            for chunk in iter(lambda: resp.read(1 << 16), b""):
                h.update(chunk)
                out.write(chunk)
    except BaseException:
        part.unlink(missing_ok=True)
        raise
    if h.hexdigest() != expected:
        part.unlink(missing_ok=True)
        raise ValueError(
            f"download of {url} has sha256 {h.hexdigest()}, expected {expected}; the file was "
            f"deleted. The server copy may have changed: fetch it by hand and check it.")
    os.replace(part, target)


def fetch_file(name: str, data_dir: str | PathLike | None = None) -> Path:
    """Path of the data file ``name`` (a key of :data:`DATA_FILES`), downloading it if needed.

    Looks in ``data_dir``, ``$REPLICA_DATA``, ``./data`` and ``../shared/data`` in that order
    (each as ``<dir>/<relative path>``, e.g. ``<dir>/sonar/sonar.mines``) and returns the first
    hit after checking its sha256 (``ValueError`` on a mismatch; the file is left in place). If
    none holds it, downloads it from the UCI repository into ``<root>/<relative path>`` with
    ``<root>`` = ``data_dir``, else ``$REPLICA_DATA``, else ``./data``. A download with the wrong
    sha256 is deleted and raises ``ValueError``; a failed download raises
    ``FileNotFoundError`` naming every place searched and the URL.
    """
    if name not in DATA_FILES:
        raise ValueError(f"name must be one of {sorted(DATA_FILES)}, got {name!r}")
    rel, sha, url = DATA_FILES[name]
    searched = []
    for label, directory in _candidates(data_dir):
        if directory is None:
            searched.append(f"  - {label}: (not set)")
            continue
        path = directory / rel
        searched.append(f"  - {label}: {path}")
        if path.is_file():
            _verify(path, sha)
            return path
    root = next(d for _, d in _candidates(data_dir) if d is not None)
    target = root / rel
    _log.info("downloading %s to %s", url, target)
    try:
        _download(url, target, sha)
    except (urllib.error.URLError, OSError, http.client.HTTPException) as exc:
        raise FileNotFoundError(
            f"data file {name!r} not found in:\n" + "\n".join(searched)
            + f"\nand downloading it from {url} to {target} failed: {exc}\n"
            f"Download it by hand into one of those directories (as {rel}), or set ${_ENV}."
        ) from exc
    return target


# --------------------------------------------------------------------------------------------
# Sonar (Sect. 3.2.4)
# --------------------------------------------------------------------------------------------

class _Split:
    """Train/test views of the per-sample arrays of a data set with an ``is_train`` mask."""

    is_train: np.ndarray

    X: np.ndarray
    y: np.ndarray

    def _part(self, arr: np.ndarray, train: bool) -> np.ndarray:
        return arr[self.is_train] if train else arr[~self.is_train]

    @property
    def X_train(self) -> np.ndarray:
        """Training features."""
        return self._part(self.X, True)

    @property
    def y_train(self) -> np.ndarray:
        """Training labels."""
        return self._part(self.y, True)

    @property
    def X_test(self) -> np.ndarray:
        """Test features."""
        return self._part(self.X, False)

    @property
    def y_test(self) -> np.ndarray:
        """Test labels."""
        return self._part(self.y, False)


@dataclass(frozen=True, eq=False)
class SonarData(_Split):
    """Sonar mines vs. rocks, with the fixed "aspect-angle dependent" split.

    Rows are in the order of ``sonar.all-data``: the 97 rocks of ``sonar.rocks``, then the 111
    mines of ``sonar.mines``, each in file order. The ``*_train`` / ``*_test`` properties keep
    that order.

    Attributes
    ----------
    X : ndarray (208, 60) float64, energies in 60 frequency bands, in [0, 1].
    y : ndarray (208,) of str, "M" (mine, metal cylinder) or "R" (rock).
    ids : ndarray (208,) of str, the record identifiers ``CMnnn`` / ``CRnnn``.
    is_train : ndarray (208,) bool, True for records marked ``*`` (training set; 104 = M 49 +
        R 55), False for the test set (104 = M 62 + R 42).
    feature_names : tuple of 60 str, ``"band01"`` ... ``"band60"``.
    classes : ("M", "R").
    """

    X: np.ndarray
    y: np.ndarray
    ids: np.ndarray
    is_train: np.ndarray
    feature_names: tuple[str, ...]
    classes: tuple[str, ...] = ("M", "R")

    @property
    def ids_train(self) -> np.ndarray:
        """Training record identifiers."""
        return self._part(self.ids, True)

    @property
    def ids_test(self) -> np.ndarray:
        """Test record identifiers."""
        return self._part(self.ids, False)


_SONAR_ID = re.compile(r"^(\*?)(C[MR]\d+):[ \t]*$", re.MULTILINE)
_SONAR_RECORD = re.compile(r"^(\*?)(C[MR]\d+):\s*\{([^{}]*)\}", re.MULTILINE)
_SONAR_COUNT = re.compile(r"This file contains (\d+) signals")
_SONAR_N_FEATURES = 60


def _parse_sonar_file(path: Path, label: str) -> tuple[list[str], list[bool], np.ndarray]:
    """(ids, is_train, X) from one of the original ``sonar.mines`` / ``sonar.rocks`` files.

    The file is a text header, then records ``[*]CXnnn:`` followed by ``{`` 60 numbers ``}``
    spread over several lines; a leading ``*`` marks a training sample.
    """
    text = path.read_text(encoding="ascii")
    records = _SONAR_RECORD.findall(text)
    n_ids = len(_SONAR_ID.findall(text))
    if not records or n_ids != len(records):
        raise ValueError(f"{path}: found {n_ids} record identifiers but {len(records)} "
                         f"well-formed records")
    header = _SONAR_COUNT.search(text[: text.find(records[0][1])])
    if header is not None and int(header.group(1)) != len(records):
        raise ValueError(f"{path}: header announces {header.group(1)} signals, found "
                         f"{len(records)}")
    ids, train, rows = [], [], []
    for star, rid, body in records:
        if rid[1] != label:
            raise ValueError(f"{path}: record {rid} is not of class {label!r}")
        values = body.split()
        if len(values) != _SONAR_N_FEATURES:
            raise ValueError(f"{path}: record {rid} has {len(values)} numbers, expected "
                             f"{_SONAR_N_FEATURES}")
        ids.append(rid)
        train.append(star == "*")
        rows.append([float(v) for v in values])
    if len(set(ids)) != len(ids):
        raise ValueError(f"{path}: duplicate record identifiers")
    return ids, train, np.array(rows, dtype=np.float64)


def load_sonar(data_dir: str | PathLike | None = None) -> SonarData:
    """Load the sonar data from the original ``sonar.rocks`` and ``sonar.mines`` files.

    The split is the fixed "aspect-angle dependent" one (Gorman & Sejnowski 1988): records whose
    identifier line starts with ``*`` are the 104 training samples, the others the 104 test
    samples. ``sonar.all-data`` and the derived split CSV are not needed. See :func:`fetch_file`
    for where the files are looked up (and downloaded) and :class:`SonarData` for the result.
    """
    parts = [_parse_sonar_file(fetch_file(f"sonar.{kind}", data_dir), label)
             for kind, label in (("rocks", "R"), ("mines", "M"))]
    ids = np.array([i for p in parts for i in p[0]])
    return SonarData(
        X=np.concatenate([p[2] for p in parts]),
        y=np.array([i[1] for i in ids]),
        ids=ids,
        is_train=np.array([t for p in parts for t in p[1]], dtype=bool),
        feature_names=tuple(f"band{i:02d}" for i in range(1, _SONAR_N_FEATURES + 1)),
    )


# --------------------------------------------------------------------------------------------
# Vowel (Sect. 3.2.4)
# --------------------------------------------------------------------------------------------

#: Robinson's class labels for the codes 0-10 (h-vowel-d words).
VOWEL_CLASSES = ("hid", "hId", "hEd", "hAd", "hYd", "had", "hOd", "hod", "hUd", "hud", "hed")
#: Speaker names for the codes 0-14 (0-7 training, 8-14 test), from ``vowel-context.names``.
VOWEL_SPEAKERS = ("Andrew", "Bill", "David", "Mark", "Jo", "Kate", "Penny", "Rose",
                  "Mike", "Nick", "Rich", "Tim", "Sarah", "Sue", "Wendy")


@dataclass(frozen=True, eq=False)
class VowelData(_Split):
    """Deterding vowel data with Robinson's speaker-independent split (528 train / 462 test).

    Rows are in the order of ``vowel-context.data`` (speaker, then frame, then class); the
    first 528 are the training rows (speakers 0-7, 48 per class), the last 462 the test rows
    (speakers 8-14, 42 per class).

    Attributes
    ----------
    X : ndarray (990, 10) float64, the log-area-ratio features F0-F9.
    y : ndarray (990,) int64, class codes 0-10 (see ``class_names``).
    speaker : ndarray (990,) int64, speaker codes 0-14 (see ``speaker_names``).
    sex : ndarray (990,) int64, 0 = male, 1 = female.
    is_train : ndarray (990,) bool, the file's train/test column (0 = train).
    feature_names, class_names, speaker_names : tuples of str.
    """

    X: np.ndarray
    y: np.ndarray
    speaker: np.ndarray
    sex: np.ndarray
    is_train: np.ndarray
    feature_names: tuple[str, ...] = tuple(f"F{i}" for i in range(10))
    class_names: tuple[str, ...] = VOWEL_CLASSES
    speaker_names: tuple[str, ...] = VOWEL_SPEAKERS

    @property
    def speaker_train(self) -> np.ndarray:
        """Speaker codes of the training rows (0-7)."""
        return self._part(self.speaker, True)

    @property
    def speaker_test(self) -> np.ndarray:
        """Speaker codes of the test rows (8-14)."""
        return self._part(self.speaker, False)

    @property
    def sex_train(self) -> np.ndarray:
        """Sex codes of the training rows (0 male, 1 female)."""
        return self._part(self.sex, True)

    @property
    def sex_test(self) -> np.ndarray:
        """Sex codes of the test rows (0 male, 1 female)."""
        return self._part(self.sex, False)


def load_vowel(data_dir: str | PathLike | None = None) -> VowelData:
    """Load the vowel data from ``vowel-context.data`` (990 rows x 14 whitespace columns).

    Columns: set (0 train, 1 test), speaker 0-14, sex (0 male, 1 female), features F0-F9,
    class 0-10. See :func:`fetch_file` for where the file is looked up (and downloaded) and
    :class:`VowelData` for the result.
    """
    path = fetch_file("vowel-context.data", data_dir)
    table = np.loadtxt(path, dtype=np.float64)
    if table.shape != (990, 14):
        raise ValueError(f"{path}: expected 990 rows x 14 columns, got {table.shape}")
    codes = table[:, [0, 1, 2, 13]]
    if not np.array_equal(codes, np.round(codes)):
        raise ValueError(f"{path}: the set, speaker, sex and class columns must be integers")
    codes = codes.astype(np.int64)
    return VowelData(
        X=np.ascontiguousarray(table[:, 3:13]),
        y=codes[:, 3],
        speaker=codes[:, 1],
        sex=codes[:, 2],
        is_train=codes[:, 0] == 0,
    )
