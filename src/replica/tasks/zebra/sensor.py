"""The wrist force/torque sensor and the signal-processing module of Sect. 5.2.3 (Fig. 5.8).

- :class:`ForceSensor`: the six readings sampled at 140 Hz through a 10-bit converter (Appendix
  A.3: dynamic range 1000:1, a least significant bit of about 15 grams), with additive noise.
- :func:`butterworth`: the second-order low-pass Butterworth filter at 4 Hz (Eq. 5.1), designed
  by ``scipy.signal.butter``.
- :class:`SignalProcessor`: the filter run sample by sample on the six channels, then weight
  compensation by a reading taken without contact.

Units are SI (N, N m); :data:`KGF` converts the thesis's kilogram-force thresholds. Forces are
those the environment applies to the tool, in tool coordinates (z along the tool axis, away
from the flange); torques are about the sensor's origin. Pressing down on the surface thus gives
``Fz < 0``, as in the thesis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy import signal

from replica._validation import check_number, check_random_state

__all__ = ["KGF", "ForceSensor", "SignalProcessor", "butterworth", "EQ_5_1"]

#: newtons per kilogram-force
KGF = 9.80665

#: Eq. 5.1 as printed: (numerator, denominator) in powers of z^-1.
EQ_5_1 = (np.array([0.0071, 0.0143, 0.0071]), np.array([1.0, -1.7474, 0.7758]))


def butterworth(cutoff_hz: float = 4.0, fs_hz: float = 140.0, order: int = 2):
    """Digital low-pass Butterworth filter ``(b, a)`` (bilinear transform with prewarping,
    ``scipy.signal.butter``); the defaults are those of Eq. 5.1."""
    if not 0 < cutoff_hz < fs_hz / 2:
        raise ValueError(f"cutoff_hz must lie in (0, fs/2 = {fs_hz / 2}), got {cutoff_hz}")
    if order < 1:
        raise ValueError(f"order must be at least 1, got {order}")
    return signal.butter(order, cutoff_hz, btype="low", fs=fs_hz)


@dataclass
class ForceSensor:
    """Six-axis sensor model: true wrench -> noise -> 10-bit quantisation and saturation.

    Parameters
    ----------
    force_lsb : float
        Force resolution (N); Appendix A.3 gives about 15 g.
    torque_lsb : float
        Torque resolution (N m); not given in the thesis: 15 g at 1 cm is assumed.
    bits : int
        Converter resolution (10 bits: 1024 levels, the 1000:1 dynamic range).
    noise_lsb : float
        Standard deviation of the white noise added before the converter, in LSBs.
    random_state : int or numpy Generator
    """

    force_lsb: float = 0.015 * KGF
    torque_lsb: float = 0.015 * KGF * 0.01
    bits: int = 10
    noise_lsb: float = 0.6
    random_state: int | np.random.Generator | None = 0

    def __post_init__(self):
        check_number(self.force_lsb, "ForceSensor.force_lsb (N)", low=0, low_open=True)
        check_number(self.torque_lsb, "ForceSensor.torque_lsb (N m)", low=0, low_open=True)
        check_number(self.bits, "ForceSensor.bits", low=4, high=24, integer=True)
        check_number(self.noise_lsb, "ForceSensor.noise_lsb", low=0)
        self.lsb = np.array([self.force_lsb] * 3 + [self.torque_lsb] * 3)
        self.levels = 2 ** (self.bits - 1)
        self.reseed(self.random_state)

    def reseed(self, random_state) -> None:
        self.rng = check_random_state(random_state)
        self._block = np.empty((0, 6))
        self._next = 0

    def next_block(self) -> None:
        """Draw the next block of noise (4,096 samples) from the generator."""
        self._block = self.noise_lsb * self.rng.standard_normal((4096, 6))
        self._next = 0

    def noise(self) -> np.ndarray:
        """The next sample's noise in LSBs (6,), drawn in blocks from the generator."""
        if self._next >= len(self._block):
            self.next_block()
        row = self._block[self._next]
        self._next += 1
        return row

    @property
    def full_scale(self) -> np.ndarray:
        """The largest readable magnitude per channel."""
        return self.lsb * (self.levels - 1)

    def read(self, wrench: np.ndarray) -> np.ndarray:
        """One 140 Hz sample of the six channels for the true wrench (6,)."""
        w = _six(wrench, "wrench")
        out = np.empty(6)
        _convert(w, self.noise(), self.lsb, self.levels, out)
        return out


def _six(x, name: str) -> np.ndarray:
    """``x`` as six finite floats (Fx, Fy, Fz, Mx, My, Mz), else a ValueError naming it: the
    compiled loops below read exactly six values and must never see fewer."""
    a = np.asarray(x, dtype=float)
    if a.shape != (6,):
        raise ValueError(f"{name} must be 6 numbers (Fx, Fy, Fz, Mx, My, Mz), got shape "
                         f"{a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


@numba.njit(cache=True)
def _convert(wrench, noise, lsb, levels, out):
    """Noise, rounding to the converter's counts and saturation, channel by channel."""
    for i in range(6):
        c = np.rint(wrench[i] / lsb[i] + noise[i])
        c = min(max(c, -levels), levels - 1)
        out[i] = c * lsb[i]


@numba.njit(cache=True)
def _filter_step(b, a, z, x, y):
    """One sample of a direct form II transposed filter on six channels (in place)."""
    n = z.shape[0]
    for ch in range(6):
        yc = b[0] * x[ch] + z[0, ch]
        for i in range(n - 1):
            z[i, ch] = b[i + 1] * x[ch] + z[i + 1, ch] - a[i + 1] * yc
        z[n - 1, ch] = b[n] * x[ch] - a[n] * yc
        y[ch] = yc


class SignalProcessor:
    """The signal-processing module of Fig. 5.8: low-pass filter, then weight compensation.

    ``update(sample)`` filters one six-channel sample (direct form II transposed, the delayed
    values kept between calls) and returns the compensated signal; ``record_weight()`` stores
    the current filtered value as the no-contact offset.
    """

    def __init__(self, b=None, a=None):
        if b is None and a is None:
            b, a = butterworth()
        b = np.asarray(b, dtype=float)
        a = np.asarray(a, dtype=float)
        if b.ndim != 1 or a.ndim != 1 or len(a) < 1 or a[0] == 0:
            raise ValueError("b and a must be 1-D coefficient arrays with a[0] != 0")
        n = max(len(a), len(b))
        self.b = np.pad(b, (0, n - len(b))) / a[0]
        self.a = np.pad(a, (0, n - len(a))) / a[0]
        self.z = np.zeros((n - 1, 6))
        self.filtered = np.zeros(6)
        self.offset = np.zeros(6)

    def reset(self, value: np.ndarray | None = None) -> None:
        """Clear the delays; with ``value``, start at the steady state of a constant input."""
        self.z[:] = 0.0
        self.filtered = np.zeros(6)
        if value is not None:
            value = _six(value, "value")
            zi = signal.lfilter_zi(self.b, self.a)
            self.z[:] = zi[:, None] * value[None, :]
            self.filtered = value.copy()

    def update(self, x: np.ndarray) -> np.ndarray:
        """Filter one six-channel sample; returns the compensated filtered value."""
        y = np.empty(6)
        _filter_step(self.b, self.a, self.z, _six(x, "sample"), y)
        self.filtered = y
        return y - self.offset

    def record_weight(self) -> None:
        """Weight compensation: the current filtered reading becomes the no-contact offset."""
        self.offset = self.filtered.copy()

    @property
    def compensated(self) -> np.ndarray:
        return self.filtered - self.offset
