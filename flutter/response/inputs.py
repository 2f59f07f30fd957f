"""Excitations of a response: generalized forces and prescribed control-surface motion.

Every input is a sum of delayed copies of one *base signal* b(t) (t >= 0) with a rational
Laplace transform b^(s) whose poles are simple and lie at 0 or on the imaginary axis:

    f(t) = a e sum_k c_k b(t - tau_k) H(t - tau_k),     f^(s) = a e b^(s) sum_k c_k e^(-s tau_k)

    impulse           b = delta(t)                       b^ = 1              [(0, 1)]
    step              b = H(t)                           b^ = 1/s            [(0, 1)]
    sine              b = sin(w t)                       b^ = w/(s^2 + w^2)  [(0, 1)]
    one_minus_cosine  b = (1 - cos(w t))/2, w = 2 pi/t_p  b^ = w^2/(2 s (s^2 + w^2))  [(0, 1), (t_p, -1)]
    control_surface   the flap angle delta(t) = a b(t) with the same versine b:
        shape "one_minus_cosine": a pulse of length t_p, [(0, 1), (t_p, -1)]
        shape "smoothed_step": a rise in t_r to a, w = pi/t_r, [(0, 1), (t_r, 1)]

(the versine identity (1 - cos w(t - t_r))/2 = 1 - (1 - cos w t)/2 for w t_r = pi gives the
smoothed step). The delays are applied by superposition in the time domain, so that every
inversion method only inverts e^(st) b^(s) with no growing factor e^(-s tau).

Units: a in the units of the generalized force (N m per unit coordinate; per metre of span in
2-D), times s for an impulse; radians for a control-surface rotation.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

__all__ = ["Excitation", "INPUTS", "CONTROL_SHAPES", "BaseSignal", "ResponseInputError"]

#: Kinds of input accepted by ``Excitation.kind``.
INPUTS = ("impulse", "step", "sine", "one_minus_cosine", "control_surface")
#: Time shapes of a prescribed control-surface rotation.
CONTROL_SHAPES = ("one_minus_cosine", "smoothed_step")


class ResponseInputError(ValueError):
    """An excitation that breaks a stated rule (the message names the field)."""


@dataclass(frozen=True)
class BaseSignal:
    """b(t) and b^(s) of the module docstring.

    Attributes
    ----------
    kind : {"delta", "step", "sine", "versine"}
    omega : float
        w [rad/s] (sine, versine); 0 otherwise.
    """

    kind: str
    omega: float = 0.0

    def transform(self, s):
        """b^(s), s (...) complex -> (...)."""
        s = np.asarray(s, dtype=complex)
        w = self.omega
        if self.kind == "delta":
            return np.ones_like(s)
        if self.kind == "step":
            return 1.0 / s
        if self.kind == "sine":
            return w / (s * s + w * w)
        return w * w / (2.0 * s * (s * s + w * w))

    def poles(self):
        """(poles, residues) of b^(s): simple poles on the imaginary axis (complex arrays)."""
        w = self.omega
        if self.kind == "delta":
            return np.zeros(0, complex), np.zeros(0, complex)
        if self.kind == "step":
            return np.array([0j]), np.array([1.0 + 0j])
        if self.kind == "sine":
            return np.array([1j * w, -1j * w]), np.array([-0.5j, 0.5j])
        return np.array([0j, 1j * w, -1j * w]), np.array([0.5, -0.25, -0.25], dtype=complex)

    def value(self, t, derivative: int = 0):
        """b(t) and its derivatives for t >= 0 (the delta is handled by the caller: 0 here)."""
        t = np.asarray(t, dtype=float)
        w = self.omega
        if self.kind == "delta":
            return np.zeros_like(t)
        if self.kind == "step":
            return np.ones_like(t) if derivative == 0 else np.zeros_like(t)
        if self.kind == "sine":
            return (w ** derivative) * np.sin(w * t + 0.5 * math.pi * derivative)
        if derivative == 0:
            return 0.5 * (1.0 - np.cos(w * t))
        return -0.5 * (w ** derivative) * np.cos(w * t + 0.5 * math.pi * derivative)


def _positive(value, name):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not math.isfinite(value) \
            or value <= 0:
        raise ResponseInputError(f"`{name}` must be a finite number > 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Excitation:
    """An input of the response (module docstring).

    Parameters
    ----------
    kind : str
        One of ``INPUTS``.
    coordinate : str or tuple of str
        The generalized coordinate(s) forced; for ``control_surface`` the one flap coordinate
        whose motion is prescribed (it leaves the unknowns).
    amplitude : float or tuple of float
        a per coordinate: generalized force [N m] (x [s] for an impulse), or the flap angle
        [rad]. One value for each coordinate.
    frequency_hz : float, optional
        Frequency of the sine [Hz].
    pulse_s : float, optional
        Length t_p of a 1 - cos pulse, or rise time t_r of a smoothed step [s].
    shape : str
        Time shape of a control-surface motion: one of ``CONTROL_SHAPES``.
    """

    kind: str
    coordinate: object
    amplitude: object = 1.0
    frequency_hz: float | None = None
    pulse_s: float | None = None
    shape: str = "one_minus_cosine"

    def __post_init__(self):
        if self.kind not in INPUTS:
            raise ResponseInputError(f"`input` must be one of {', '.join(INPUTS)}, got {self.kind!r}")
        coords = (self.coordinate,) if isinstance(self.coordinate, str) else tuple(self.coordinate)
        if not coords or not all(isinstance(c, str) and c for c in coords):
            raise ResponseInputError(f"`coordinate` must be a coordinate name or a list of names, got "
                                     f"{self.coordinate!r}")
        if len(set(coords)) != len(coords):
            raise ResponseInputError(f"`coordinate` must not repeat a name, got {coords!r}")
        amp = self.amplitude
        amps = (amp,) * len(coords) if isinstance(amp, numbers.Real) else tuple(amp)
        if len(amps) != len(coords) or not all(isinstance(a, numbers.Real) and not isinstance(a, bool)
                                               and math.isfinite(a) for a in amps):
            raise ResponseInputError(f"`amplitude` must be a finite number per coordinate ({len(coords)}), "
                                     f"got {self.amplitude!r}")
        object.__setattr__(self, "coordinate", coords)
        object.__setattr__(self, "amplitude", tuple(float(a) for a in amps))
        if self.kind == "control_surface":
            if len(coords) != 1:
                raise ResponseInputError(f"`coordinate` of a control_surface input must be one flap "
                                         f"coordinate, got {coords!r}")
            if self.shape not in CONTROL_SHAPES:
                raise ResponseInputError(f"`shape` must be one of {', '.join(CONTROL_SHAPES)}, got {self.shape!r}")
        if self.kind == "sine":
            object.__setattr__(self, "frequency_hz", _positive(self.frequency_hz, "frequency_hz"))
        if self.kind in ("one_minus_cosine", "control_surface"):
            object.__setattr__(self, "pulse_s", _positive(self.pulse_s, "pulse_s"))

    # ------------------------------------------------------------------ the signal
    @property
    def base(self) -> BaseSignal:
        if self.kind == "impulse":
            return BaseSignal("delta")
        if self.kind == "step":
            return BaseSignal("step")
        if self.kind == "sine":
            return BaseSignal("sine", 2.0 * math.pi * self.frequency_hz)
        if self.kind == "control_surface" and self.shape == "smoothed_step":
            return BaseSignal("versine", math.pi / self.pulse_s)
        return BaseSignal("versine", 2.0 * math.pi / self.pulse_s)

    @property
    def pieces(self) -> tuple:
        """((tau_k [s], c_k), ...) of the module docstring."""
        if self.kind in ("impulse", "step", "sine"):
            return ((0.0, 1.0),)
        if self.kind == "control_surface" and self.shape == "smoothed_step":
            return ((0.0, 1.0), (self.pulse_s, 1.0))
        return ((0.0, 1.0), (self.pulse_s, -1.0))

    @property
    def is_control(self) -> bool:
        return self.kind == "control_surface"

    def signal(self, t, derivative: int = 0, jumps: str = "right"):
        """sum_k c_k b^(d)(t - tau_k) H(t - tau_k) at times t [s] (0 for the impulse).

        ``jumps="mean"`` takes the mean of the left and right limits at t = tau_k > 0 (where
        b^(d)(0) != 0 the piece switches on with a jump): the trapezoidal rule of a time
        marching then stays second order."""
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        span = float(np.max(np.abs(t))) if t.size else 0.0
        for tau, c in self.pieces:
            on = t >= tau
            out[on] += c * self.base.value(t[on] - tau, derivative)
            if jumps == "mean" and tau > 0:
                at = np.abs(t - tau) <= 1e-12 * max(span, tau)
                out[at] -= 0.5 * c * self.base.value(np.zeros(1), derivative)[0]
        return out

    def check_coordinates(self, names):
        """Raise ResponseInputError when a coordinate is not one of ``names``."""
        bad = [c for c in self.coordinate if c not in names]
        if bad:
            raise ResponseInputError(f"`coordinate` {bad[0]!r} is not a coordinate of the problem; valid: "
                                     f"{', '.join(names)}")

    def to_dict(self) -> dict:
        return {"input": self.kind, "coordinate": list(self.coordinate), "amplitude": list(self.amplitude),
                "frequency_hz": self.frequency_hz, "pulse_s": self.pulse_s,
                "shape": self.shape if self.is_control else None}
