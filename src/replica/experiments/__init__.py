"""One function per thesis experiment, named after what it reproduces (``ch3.table_3_1``).

Each chapter module has a ``SCALES`` table, one entry per mode (smoke, quick, full), and a
``scale(mode)`` that picks it (:func:`pick_scale`). :func:`scheduler_address` checks the
address of a Dask scheduler the long runs may be sent to (``ch5.run_all``).
"""

import re

from ..figures import MODES

_ADDRESS = re.compile(r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9._-]*):([0-9]{1,5})")


def pick_scale(scales: dict, mode: str):
    """The entry of ``scales`` for ``mode``; a ValueError naming the modes otherwise."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    return scales[mode]


def scheduler_address(address) -> str:
    """``address`` when it is a Dask scheduler address ``tcp://host:port`` (or ``tls://``;
    an IPv6 host in brackets); a ValueError saying the expected form otherwise (a TypeError
    for what is not a string)."""
    if not isinstance(address, str):
        raise TypeError(f"a scheduler address must be a string like 'tcp://host:8786', "
                         f"got {address!r}")
    m = _ADDRESS.fullmatch(address.strip())
    if m is None or not 0 < int(m.group(3)) < 65536:
        raise ValueError(f"a scheduler address has the form tcp://host:port (or tls://), "
                         f"e.g. 'tcp://node01:8786', got {address!r}")
    return address.strip()
