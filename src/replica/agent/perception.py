"""The perception part of the architecture of Fig. 5.3: SOM features of the filtered torques,
location regions of the accumulated motion, and the state that joins them (Sects. 5.2-5.3.1)."""

from __future__ import annotations

import hashlib
import math
from numbers import Integral, Real

import numpy as np

from replica.learning.som import SOM

__all__ = ["SOMFeatures", "LocationRegions", "Perception", "perception_for", "settings_of",
           "N_UNITS", "PEG_ACTIONS"]

#: the SOM of Sect. 5.3: 6 x 4 units
N_UNITS = 24
#: actions per peg: 8 directions, plus 2 rotations where the peg is not round
PEG_ACTIONS = {"cylinder": 8, "square": 10, "triangle": 10}


def _check_positive(name, value, integer=False):
    if integer:
        ok = isinstance(value, Integral) and not isinstance(value, bool) and value >= 1
    else:
        ok = isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value) \
            and value > 0
    if not ok:
        kind = "a positive integer" if integer else "a positive number"
        raise ValueError(f"{name} must be {kind}, got {value!r}")


# ---------------------------------------------------------------------------- features
class SOMFeatures:
    """Feature extraction (Sect. 5.2.3): the winner unit of a trained SOM over the filtered
    torques ``(Mx, My, Mz)``, Eq. 3.1 ``c = argmin_i |w_i - z|``, with the torques scaled
    first, ``z = (x - center) / scale``.

    The thesis leaves the scaling of the map's inputs open. Unscaled, the Euclidean winner
    weighs each torque by its spread; in the cell Mz spreads about a tenth as much as Mx and
    My, so the map all but ignores it (the torque about the hole axis, the one that tells the
    yaw error). The chapter's maps are trained on per-channel standardised torques and keep
    the centre and scale with the codebook (:func:`replica.experiments.ch5.trained_som`).

    Parameters
    ----------
    som : replica.learning.som.SOM
        A trained map whose codebook has 3 columns (the scaled torque space).
    center, scale : array-like (3,), optional
        The scaling of the inputs (default 0 and 1: raw torques in N m).
    """

    n_inputs = 3

    def __init__(self, som: SOM, center=None, scale=None):
        if not isinstance(som, SOM):
            raise TypeError(f"som must be a replica.learning.SOM, got {type(som).__name__}")
        cb = getattr(som, "codebook_", None)
        if cb is None:
            raise ValueError("som has no codebook: train it (fit) before using it as a "
                             "feature extractor")
        if cb.ndim != 2 or cb.shape[1] != self.n_inputs:
            raise ValueError(f"som must map the {self.n_inputs} torques (Mx, My, Mz): its "
                             f"codebook has shape {cb.shape}, expected (n_units, 3)")
        c = np.zeros(3) if center is None else np.asarray(center, dtype=float)
        sc = np.ones(3) if scale is None else np.asarray(scale, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(f"center must be 3 finite numbers, got {center!r}")
        if sc.shape != (3,) or not np.all(np.isfinite(sc)) or np.any(sc <= 0):
            raise ValueError(f"scale must be 3 positive finite numbers, got {scale!r}")
        self.som = som
        self.center = c
        self.scale = sc
        self._cb = np.asarray(cb, dtype=float)

    @property
    def n_features(self) -> int:
        """Number of feature values (the map's units)."""
        return self._cb.shape[0]

    def settings(self) -> dict:
        """What the feature depends on: a hash of the codebook and the input scaling."""
        digest = hashlib.sha256()
        for a in (self._cb, self.center, self.scale):
            digest.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
        return {"kind": "som", "n_units": self.n_features, "sha256": digest.hexdigest()}

    def transform(self, torques) -> np.ndarray:
        """Torques (n, 3) or (3,) in the map's scaled space."""
        return (np.asarray(torques, dtype=float) - self.center) / self.scale

    def __call__(self, torque) -> int:
        """The winner unit of one torque vector (3,)."""
        t = np.asarray(torque, dtype=float)
        if t.shape != (3,) or not np.isfinite(t).all():
            raise ValueError(f"torque must be 3 finite numbers (Mx, My, Mz), got {t.tolist()}")
        d = self._cb - (t - self.center) / self.scale
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))


class LocationRegions:
    """Location features (Sect. 5.3.1): the region of the exploration area the accumulated
    motion estimate lies in.

    The plane is cut at ``thresholds`` (m) on x and on y (thesis: -2 and +2 mm, 9 regions in
    the exploration square); for pegs that are not round the rotation is cut into
    ``n_angle_segments`` equal segments over ``+-angle_range_deg`` (thesis: 3 over +-14
    degrees). Region number ``(angle * ny + iy) * nx + ix``.

    Parameters
    ----------
    thresholds : sequence of float
        Increasing cut points in m, the same on x and y.
    n_angle_segments : int
        1 for the cylinder, 3 for the square and the triangle.
    angle_range_deg : float
        Half-range of the rotation covered by the segments.
    frame_yaw_deg : float
        The location is read in a frame turned by this angle about the vertical (the frame of
        the motion directions); 0 is the robot base frame.
    """

    def __init__(self, thresholds=(-0.002, 0.002), n_angle_segments: int = 1,
                 angle_range_deg: float = 14.0, frame_yaw_deg: float = 0.0):
        t = np.asarray(thresholds, dtype=float)
        if t.ndim != 1 or len(t) < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError(f"thresholds must be increasing finite numbers (m), got "
                             f"{thresholds!r}")
        _check_positive("n_angle_segments", n_angle_segments, integer=True)
        _check_positive("angle_range_deg", angle_range_deg)
        if not (isinstance(frame_yaw_deg, Real) and math.isfinite(frame_yaw_deg)):
            raise ValueError(f"frame_yaw_deg must be a finite number, got {frame_yaw_deg!r}")
        self.thresholds = thresholds
        self.n_angle_segments = n_angle_segments
        self.angle_range_deg = angle_range_deg
        self.frame_yaw_deg = frame_yaw_deg
        self._t = t
        a = math.radians(frame_yaw_deg)
        self._rot = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
        self._edges = np.linspace(-angle_range_deg, angle_range_deg, n_angle_segments + 1)[1:-1]

    @property
    def n_cells(self) -> int:
        """Regions per axis of the plane."""
        return len(self._t) + 1

    @property
    def n_regions(self) -> int:
        return self.n_cells ** 2 * self.n_angle_segments

    def settings(self) -> dict:
        """The cut points, angle segments and frame (what the region depends on)."""
        return {"kind": "regions", "thresholds": [float(v) for v in self._t],
                "n_angle_segments": int(self.n_angle_segments),
                "angle_range_deg": float(self.angle_range_deg),
                "frame_yaw_deg": float(self.frame_yaw_deg)}

    def __call__(self, location) -> int:
        """The region of one location ``(dx m, dy m, dyaw degrees)``."""
        loc = np.asarray(location, dtype=float)
        if loc.shape != (3,) or not np.isfinite(loc).all():
            raise ValueError(f"location must be 3 finite numbers (dx m, dy m, dyaw degrees), "
                             f"got {loc.tolist()}")
        xy = self._rot @ loc[:2]
        ix = int(np.searchsorted(self._t, xy[0], side="right"))
        iy = int(np.searchsorted(self._t, xy[1], side="right"))
        ia = int(np.searchsorted(self._edges, loc[2], side="right"))
        return (ia * self.n_cells + iy) * self.n_cells + ix


class Perception:
    """State identification (Sect. 5.2.3): ``state = unit * n_regions + region``, the
    Cartesian product of the SOM winner and the location region.

    Parameters
    ----------
    features : SOMFeatures or any callable torque -> int with ``n_features``
    regions : LocationRegions or any callable location -> int with ``n_regions``
    """

    def __init__(self, features, regions):
        for name, obj, attr in (("features", features, "n_features"),
                                ("regions", regions, "n_regions")):
            if not callable(obj) or not isinstance(getattr(obj, attr, None), Integral):
                raise TypeError(f"{name} must be callable with an integer {attr}, got "
                                f"{type(obj).__name__}")
        self.features = features
        self.regions = regions

    @property
    def n_states(self) -> int:
        return self.features.n_features * self.regions.n_regions

    def settings(self) -> dict:
        """The settings of the features and the regions (see :func:`settings_of`)."""
        return {"features": settings_of(self.features), "regions": settings_of(self.regions)}

    def index(self, unit, region):
        """State of a (unit, region) pair (arrays allowed)."""
        return np.asarray(unit) * self.regions.n_regions + np.asarray(region)

    def decode(self, state):
        """(unit, region) of a state (arrays allowed): the inverse of :meth:`index`."""
        return np.divmod(np.asarray(state), self.regions.n_regions)

    def __call__(self, obs: dict) -> int:
        """The state of one observation of :class:`replica.tasks.zebra.PegInHoleEnv`."""
        return int(self.index(self.features(obs["torque"]), self.regions(obs["location"])))


def perception_for(som: SOM, peg: str, frame_yaw_deg: float = 0.0, center=None,
                   scale=None) -> Perception:
    """The thesis's perception for a peg: SOM winner x 9 regions (x 3 angle segments unless
    the peg is the cylinder); ``center`` and ``scale`` are the map's input scaling
    (:class:`SOMFeatures`)."""
    if peg not in PEG_ACTIONS:
        raise ValueError(f"unknown peg {peg!r}; expected one of {sorted(PEG_ACTIONS)}")
    n_seg = 1 if peg == "cylinder" else 3
    return Perception(SOMFeatures(som, center, scale),
                      LocationRegions(n_angle_segments=n_seg, frame_yaw_deg=frame_yaw_deg))


def settings_of(obj) -> dict | str:
    """What a perception or policy's results depend on, for a checkpoint's key: its
    ``settings()`` when it has one, else its type's name."""
    fn = getattr(obj, "settings", None)
    return fn() if callable(fn) else type(obj).__qualname__
