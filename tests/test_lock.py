"""The lock (``constraints.txt``) under which every nox session installs: one version per
package, and the same versions as the pins of ``pyproject.toml``."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from replica.book.reproduce import lock_difference

ROOT = Path(__file__).resolve().parents[1]


def _canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _lock() -> dict[str, str]:
    out = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        m = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)==([0-9][^\s+]*)", line.strip())
        assert m, f"constraints.txt: {line!r} is not name==version (no local label)"
        name = _canonical(m[1])
        assert name not in out, f"constraints.txt names {name} twice"
        out[name] = m[2]
    return out


def test_the_lock_holds_every_pin_of_pyproject_at_its_version():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    pins = list(project["dependencies"])
    for extra in project["optional-dependencies"].values():
        pins += extra
    lock = _lock()
    for pin in pins:
        name, version = pin.split("==")
        assert lock.get(_canonical(name)) == version, (
            f"pyproject.toml pins {pin}, constraints.txt has {lock.get(_canonical(name))}: "
            "run `nox -s lock`")


def test_the_lock_covers_every_extra():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    noxfile = (ROOT / "noxfile.py").read_text()
    extras = re.search(r'^EXTRAS = "([^"]+)"', noxfile, re.M)[1].split(",")
    assert sorted(extras) == sorted(project["optional-dependencies"])
    assert noxfile.count('session.install("-c", LOCK') == 1
    # every other install goes through the lock, except the lock's own resolve
    assert noxfile.count("session.install(") == 2


def test_a_package_off_the_lock_is_named(tmp_path):
    (tmp_path / "constraints.txt").write_text("# c\nnumpy==0.0.1\nNo_Such-Package==1.0\n")
    diff = lock_difference(tmp_path / "constraints.txt")
    import numpy
    assert diff == {"numpy": {"lock": "0.0.1", "installed": numpy.__version__}}
    assert lock_difference(tmp_path / "absent.txt") is None
