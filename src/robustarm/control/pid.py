"""A continuous-time PID law with derivative filter, output saturation and anti-windup.

The law, with ``e = r - y`` (rad) and ``u`` in volts::

    u     = Kp e + I + D,             u_sat = clip(u, -limit, +limit)
    I'    = Ki e                      (anti_windup = "none")
    I'    = 0 while u is saturated and Ki e pushes it further out, else Ki e
                                      (anti_windup = "clamping", conditional integration;
                                       ramped over CLAMPING_RAMP * limit, see there)
    I'    = Ki e + (u_sat - u) / Tt   (anti_windup = "back_calculation")
    D(s)  = Kd s / (1 + s Tf) v(s),   Tf = Td / N,  v = e ("error") or -y ("measurement")

``I`` is the integral term itself (volts), so back-calculation feeds it
``(u_sat - u) / Tt`` directly. The filter is realised with the state
``xf``: ``Tf xf' = v - xf`` and ``D = Kd (v - xf) / Tf``; ``xf(0) = 0`` gives
the usual derivative kick ``Kp N r`` for a step on the error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

from ..errors import InputError, InputTypeError
from .. import _validate

ANTI_WINDUP = ("none", "clamping", "back_calculation")
"""Anti-windup schemes understood by :class:`PidController`."""

DERIVATIVE_ON = ("error", "measurement")
"""What the derivative term differentiates."""

CLAMPING_RAMP = 1e-3
"""Width, as a fraction of the limit, over which clamping switches the integrator off.

Switching ``I'`` from ``Ki e`` to 0 exactly at ``|u| = limit`` makes the
right-hand side discontinuous; when integration pushes ``u`` back out at once
(a sliding mode on the limit) an adaptive solver then chatters with ever
smaller steps. Ramping ``I'`` to 0 between ``limit`` and
``limit (1 + CLAMPING_RAMP)`` keeps it continuous; ``u_sat`` is unchanged and
the integral term winds up only about ``CLAMPING_RAMP * limit`` (12 mV at 12 V)
beyond where exact clamping would stop it.
"""


@dataclass(frozen=True)
class PidGains:
    """Parallel-form PID gains ``u = Kp e + Ki int(e) dt + Kd de/dt``.

    Parameters
    ----------
    Kp : float
        Proportional gain, V/rad (> 0).
    Ki : float
        Integral gain, V/(rad s) (>= 0; 0 for PD).
    Kd : float
        Derivative gain, V s/rad (>= 0; 0 for PI).
    rule : str
        How the gains were obtained, e.g. ``"ziegler_nichols"``.
    Ku, Tu : float or None
        Ultimate gain (V/rad) and period (s) the rule started from, if any.
    """

    Kp: float
    Ki: float
    Kd: float
    rule: str = "manual"
    Ku: float | None = None
    Tu: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "Kp", _validate.positive_number("Kp", self.Kp))
        object.__setattr__(self, "Ki", _validate.positive_number("Ki", self.Ki, allow_zero=True))
        object.__setattr__(self, "Kd", _validate.positive_number("Kd", self.Kd, allow_zero=True))
        if not isinstance(self.rule, str) or not self.rule:
            raise InputTypeError(f"rule: expected a non-empty string, got {self.rule!r}")
        for name in ("Ku", "Tu"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _validate.positive_number(name, getattr(self, name)))

    @property
    def Ti(self) -> float:
        """Integral time ``Kp / Ki``, s (``inf`` when ``Ki == 0``)."""
        return self.Kp / self.Ki if self.Ki > 0 else math.inf

    @property
    def Td(self) -> float:
        """Derivative time ``Kd / Kp``, s."""
        return self.Kd / self.Kp

    @classmethod
    def from_times(cls, Kp: float, Ti: float, Td: float, **kwargs) -> "PidGains":
        """Gains from the ideal (ISA) form ``Kp (1 + 1/(Ti s) + Td s)``; ``Ti = inf`` for PD."""
        Kp = _validate.positive_number("Kp", Kp)
        pd_only = isinstance(Ti, (int, float, np.floating)) and Ti == math.inf
        Ki = 0.0 if pd_only else Kp / _validate.positive_number("Ti", Ti)
        Td = _validate.positive_number("Td", Td, allow_zero=True)
        return cls(Kp=Kp, Ki=Ki, Kd=Kp * Td, **kwargs)




@dataclass(frozen=True)
class PidController:
    """Parallel PID with a first-order derivative filter, saturation and anti-windup.

    Parameters
    ----------
    gains : PidGains
        ``Kp`` (V/rad), ``Ki`` (V/(rad s)), ``Kd`` (V s/rad).
    derivative_filter : float
        ``N`` (> 0) in ``Kd s / (1 + s Td / N)``; the derivative gain is
        limited to ``Kp N`` at high frequency.
    output_limit : float or None
        Symmetric actuator limit, V (> 0); ``None`` for no saturation.
    anti_windup : str
        One of :data:`ANTI_WINDUP`; anything but ``"none"`` needs an
        ``output_limit``.
    tracking_time : float or None
        Back-calculation time constant ``Tt``, s (> 0); ``None`` means
        ``sqrt(Ti Td)``, or ``Ti`` when ``Td == 0``. Only with
        ``anti_windup = "back_calculation"``.
    derivative_on : str
        One of :data:`DERIVATIVE_ON`; ``"measurement"`` avoids the kick on
        reference steps.
    """

    gains: PidGains
    derivative_filter: float = 10.0
    output_limit: float | None = None
    anti_windup: str = "none"
    tracking_time: float | None = None
    derivative_on: str = "error"
    _law: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.gains, PidGains):
            raise InputTypeError(f"gains: expected a PidGains, got {self.gains!r} ({type(self.gains).__name__})")
        object.__setattr__(self, "derivative_filter",
                           _validate.positive_number("derivative_filter", self.derivative_filter))
        if self.output_limit is not None:
            object.__setattr__(self, "output_limit", _validate.positive_number("output_limit", self.output_limit))
        if not isinstance(self.anti_windup, str) or self.anti_windup not in ANTI_WINDUP:
            raise InputError(f"anti_windup: expected one of {list(ANTI_WINDUP)}, got {self.anti_windup!r}")
        if self.anti_windup != "none" and self.output_limit is None:
            raise InputError(f"anti_windup: expected 'none' when output_limit is None (nothing saturates), "
                             f"got {self.anti_windup!r}")
        if self.tracking_time is not None:
            if self.anti_windup != "back_calculation":
                raise InputError(f"tracking_time: expected None unless anti_windup = 'back_calculation' "
                                 f"(anti_windup is {self.anti_windup!r}), got {self.tracking_time!r}")
            object.__setattr__(self, "tracking_time", _validate.positive_number("tracking_time", self.tracking_time))
        if not isinstance(self.derivative_on, str) or self.derivative_on not in DERIVATIVE_ON:
            raise InputError(f"derivative_on: expected one of {list(DERIVATIVE_ON)}, got {self.derivative_on!r}")
        object.__setattr__(self, "_law", self._coefficients())

    def _coefficients(self) -> tuple:
        """Constants of :meth:`evaluate`, computed once (``Kd / Tf = Kp N``)."""
        g = self.gains
        derivative = g.Kd > 0
        back = self.anti_windup == "back_calculation" and g.Ki > 0
        return (g.Kp, g.Ki, g.Kp * self.derivative_filter if derivative else 0.0,
                1.0 / self.Tf if derivative else 0.0, self.derivative_on == "error",
                math.inf if self.output_limit is None else self.output_limit,
                ANTI_WINDUP.index(self.anti_windup), 1.0 / self.Tt if back else 0.0)

    @property
    def Tf(self) -> float:
        """Derivative filter time constant ``Td / N``, s (0 when ``Kd == 0``)."""
        return self.gains.Td / self.derivative_filter

    @property
    def Tt(self) -> float:
        """Back-calculation time constant, s: ``tracking_time`` or its default."""
        if self.tracking_time is not None:
            return self.tracking_time
        Ti, Td = self.gains.Ti, self.gains.Td
        return math.sqrt(Ti * Td) if Td > 0 else Ti

    def transfer_function(self) -> control.TransferFunction:
        """The linear (unsaturated) law from ``e`` to ``u``: ``Kp + Ki/s + Kd s / (1 + s Tf)``.

        With ``derivative_on = "measurement"`` it is the feedback path (from
        ``-y``); the reference then enters through ``Kp + Ki/s`` only.
        """
        Kp, Ki, Kd, Tf = self.gains.Kp, self.gains.Ki, self.gains.Kd, self.Tf
        s = control.tf("s")
        law = control.tf([Kp], [1.0]) + control.tf([Ki], [1.0, 0.0])
        if Kd > 0:
            law = law + Kd * s / (1.0 + Tf * s)
        return law

    def evaluate(self, error: float, measurement: float, integral: float,
                 filtered: float) -> tuple[float, float, float, float]:
        """One evaluation of the law (scalars; the simulator's inner loop).

        Parameters
        ----------
        error : float
            ``e = r - y``, rad.
        measurement : float
            ``y``, rad.
        integral : float
            The integral term ``I``, V.
        filtered : float
            The derivative filter state ``xf``, rad.

        Returns
        -------
        u_sat, u, d_integral, d_filtered : float
            Saturated and unsaturated output (V) and the time derivatives of
            ``I`` (V/s) and ``xf`` (rad/s).
        """
        Kp, Ki, kd_over_tf, inv_tf, on_error, limit, mode, inv_tt = self._law
        lag = (error if on_error else -measurement) - filtered
        u = Kp * error + integral + kd_over_tf * lag
        u_sat = min(max(u, -limit), limit)
        d_integral = Ki * error
        if mode == 1 and d_integral * u > 0:          # clamping, and integrating pushes |u| up
            excess = (abs(u) - limit) / (CLAMPING_RAMP * limit)
            if excess > 0:
                d_integral *= max(0.0, 1.0 - excess)
        elif mode == 2:                                # back-calculation
            d_integral += (u_sat - u) * inv_tt
        return u_sat, u, d_integral, inv_tf * lag

    def output(self, error, measurement, integral, filtered) -> tuple[np.ndarray, np.ndarray]:
        """Saturated and unsaturated output ``(u_sat, u)``, V, for arrays of samples.

        The same ``u`` as :meth:`evaluate`, vectorised; arguments as there.
        """
        Kp, _, kd_over_tf, _, on_error, limit, _, _ = self._law
        v = np.asarray(error if on_error else -np.asarray(measurement), dtype=float)
        u = Kp * np.asarray(error, dtype=float) + integral + kd_over_tf * (v - filtered)
        return np.clip(u, -limit, limit), u
