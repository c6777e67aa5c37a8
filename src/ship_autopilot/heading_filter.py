"""The autopilot's view of the ship through its instruments: the wave filter between the sensors and the PD (ROS-free).

On board the PD of eq. 4 does not read the true heading and yaw rate: it reads a gyro compass and a
rate-of-turn sensor, noisy, late, sometimes without a new value, and moving with the first-order wave
motion the rudder cannot and should not answer. :class:`HeadingFilter` stands between them: each
control period it takes what the instruments give (a value or None for "no new measurement"), runs
one period of the wave filter (:class:`ship_sensors.wave_filter.WaveFilter`, Fossen 2011 ch. 11), and
gives the PD the low-frequency heading and yaw rate.

The filter's input is the steering angle the actuator *has* over the period (its rudder angle
indicator or pod azimuth feedback, taken as exact), not the autopilot's command: on the cruise ship
the stabilizer shares the pods, and on the ore carrier the steering gear lags, slews at its rate
limit and has backlash; the offset state ``b`` takes up what is left.

:class:`WaveFilterSettings` is the ``wave_filter`` block of an autopilot's settings
(``config/autopilot``): the ship's Nomoto model and the filter's tuning. The measurement noises come
from the instruments the run carries (``config/sensors``), the sea's peak frequency from the run's sea.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

from ship_base.config import setting
from ship_base.units import DEG, wrap_to_pi

if TYPE_CHECKING:  # scipy stays out of an autopilot that steers on the truth (tests/test_layers.py)
    from ship_sensors.wave_filter import Estimate, WaveFilter, WaveFilterParams


def sea_peak_frequency(waves, speed: float) -> Optional[float]:
    """The frequency [rad/s] at which the ship meets the peak of a scenario's sea (``WavesConfig``; None: calm).

    The modal frequency ``2 pi / T0`` of an irregular sea (the frequency of a regular one) at encounter,
    ``|w - w^2 U cos(beta) / g|`` (:func:`ship_sim.cruise.waves.encounter_frequency`): what the officer
    sets on the autopilot as the sea.
    """
    from ship_sim.cruise.waves import encounter_frequency

    if waves is None or waves.kind == "none":
        return None
    omega = 2.0 * math.pi / waves.modal_period if waves.kind == "irregular" else waves.frequency
    return abs(float(encounter_frequency(omega, speed, waves.direction)))


@dataclass(frozen=True)
class WaveFilterSettings:
    """The ``wave_filter`` block of ``config/autopilot/<name>.yaml`` (SI inside, units in the keys).

    Attributes
    ----------
    gain : float
        Nomoto's first-order gain K [1/s] of the ship with its steering actuator.
    time_constant : float
        Nomoto's first-order time constant T [s].
    wave_damping : float
        Relative damping lambda of the wave model's resonance.
    wave_heading_std : float
        Standard deviation of the wave-frequency heading the filter expects [rad].
    yaw_acceleration_noise : float
        Square root of the intensity of the low-frequency yaw acceleration disturbance [rad/s^1.5]: how
        fast the filter lets the low-frequency yaw rate wander (wind gusts, paper 1's r_d).
    offset_walk : float
        Random-walk intensity of the rudder offset [rad/sqrt(s)].
    peak_period : float or None
        Period of the wave model's peak [s]; None: the encounter period of the run's sea's modal period
        (the sea the officer sets on the autopilot). Without a sea the filter has no wave model.
    monitor_window : float
        The heading monitor's window [s] (:class:`HeadingMonitor`).
    monitor_limit : float
        The heading monitor's alarm limit [rad]: the compass's change over the window against the
        rate-of-turn sensor's integral.
    """

    gain: float = setting("nomoto_gain_1_s", lo=0.0, lo_open=True, hi=10.0, expect="Nomoto's gain K in 1/s")
    time_constant: float = setting("nomoto_time_constant_s", lo=0.0, lo_open=True, hi=10000.0, expect="Nomoto's time constant T in s")
    wave_damping: float = setting("wave_damping", lo=0.0, lo_open=True, hi=1.0, expect="a relative damping (Fossen: 0.05-0.2)",
                                  default=0.1)
    wave_heading_std: float = setting("wave_heading_std_deg", scale=DEG, lo=0.0, lo_open=True, hi=30.0,
                                      expect="a wave-frequency heading std in deg", default=1.0 * DEG)
    yaw_acceleration_noise: float = setting("yaw_acceleration_noise_deg_s1_5", scale=DEG, lo=0.0, hi=1.0,
                                            expect="a yaw-acceleration noise in deg/s^1.5", default=1e-5)
    offset_walk: float = setting("offset_walk_deg_per_sqrt_s", scale=DEG, lo=0.0, hi=1.0,
                                 expect="a rudder-offset random walk in deg/sqrt(s)", default=0.01 * DEG)
    peak_period: Optional[float] = setting("peak_period_s", lo=1.0, hi=60.0, expect="a wave period in s, or null for the run's sea",
                                           default=None)
    monitor_window: float = setting("monitor_window_s", lo=1.0, hi=600.0, expect="a heading monitor window in s", default=30.0)
    monitor_limit: float = setting("monitor_limit_deg", scale=DEG, lo=0.1, hi=30.0, expect="a heading monitor limit in deg",
                                   default=2.0 * DEG)

    def params(self, sample_period: float, heading_noise: float, rate_noise: Optional[float],
               sea_peak_frequency: Optional[float] = None) -> "WaveFilterParams":
        """The filter's parameters at ``sample_period`` [s] for instruments of these noise stds [rad, rad/s].

        ``sea_peak_frequency`` [rad/s]: the run's sea at encounter (None: calm water); a ``peak_period``
        of the settings takes its place. A noise of 0 (an ideal instrument) is taken as 1e-5 deg (per
        second): the filter needs a positive measurement noise.
        """
        from ship_sensors.wave_filter import WaveFilterParams

        peak = 2.0 * math.pi / self.peak_period if self.peak_period is not None else sea_peak_frequency
        floor = 1e-5 * DEG
        return WaveFilterParams(gain=self.gain, time_constant=self.time_constant, sample_period=sample_period, peak_frequency=peak,
                                wave_damping=self.wave_damping, wave_heading_std=self.wave_heading_std,
                                yaw_acceleration_noise=self.yaw_acceleration_noise, offset_walk=self.offset_walk,
                                heading_noise=max(heading_noise, floor), rate_noise=None if rate_noise is None else max(rate_noise, floor))


class HeadingMonitor:
    """A frozen or wandering compass, caught against the rate-of-turn sensor (IMO MSC.64(67)'s heading monitor).

    Each control period the rate sensor's last value is integrated; at each new compass value the
    compass's change over the last ``window`` seconds is compared with that integral over the same
    time. A compass that freezes (a failed gyro still sending valid data) while the ship turns or is
    turned by the sea falls behind the rate's integral; beyond ``limit`` the compass is in doubt, and
    stays in doubt until it agrees within half the limit with the last value trusted plus the rate's
    integral since (a frozen compass never does; a recovered one at once). Both sensors see the
    wave-frequency yaw alike, so the sea does not move the comparison; the rate sensor's noise and
    drift do, by some 0.1 deg over 30 s.

    Parameters
    ----------
    window : float
        [s]
    limit : float
        [rad]
    sample_period : float
        [s]
    """

    def __init__(self, window: float, limit: float, sample_period: float) -> None:
        self.window, self.limit, self.dt = window, limit, sample_period
        self.integral = 0.0  # of the rate sensor's last value [rad]
        self.rate: Optional[float] = None
        self.samples: "deque[tuple[float, float, float]]" = deque()  # (time, compass, integral)
        self.t = 0.0
        self.discrepancy = 0.0  # the last comparison [rad]
        self.doubted = False
        self.anchor = (0.0, 0.0, 0.0)  # the sample the doubt is measured from: the window's oldest when it began

    def step(self, heading: Optional[float], rate: Optional[float], periods: int = 1) -> bool:
        """One control period (or ``periods``) with what the compass and the rate sensor give; True while the compass is in doubt."""
        if self.rate is not None:
            self.integral += self.rate * self.dt * periods
        self.t += self.dt * periods
        if rate is not None:
            self.rate = rate
        if heading is None:
            return self.doubted
        if self.doubted:  # against the last trusted value: a frozen compass stays in doubt, a recovered one agrees again
            _, h0, i0 = self.anchor
            self.discrepancy = float(wrap_to_pi(heading - h0)) - (self.integral - i0)
            if abs(self.discrepancy) <= 0.5 * self.limit:
                self.doubted = False
                self.samples.clear()
        self.samples.append((self.t, heading, self.integral))
        while len(self.samples) > 1 and self.samples[1][0] <= self.t - self.window:
            self.samples.popleft()
        t0, h0, i0 = self.samples[0]
        if not self.doubted and self.t - t0 >= self.window:
            self.discrepancy = float(wrap_to_pi(heading - h0)) - (self.integral - i0)
            if abs(self.discrepancy) > self.limit:
                self.doubted, self.anchor = True, self.samples[0]
        return self.doubted


class HeadingFilter:
    """The wave filter run once per control period: the small mutable shell around :mod:`ship_sensors.wave_filter`.

    While its :class:`HeadingMonitor` doubts the compass, the filter leaves the compass out and steers on
    the rate sensor's integral (its prediction and rate updates): the autopilot never steers on a
    frozen heading.

    Parameters
    ----------
    wave_filter : WaveFilter
    monitor : HeadingMonitor, optional
    """

    def __init__(self, wave_filter: "WaveFilter", monitor: Optional[HeadingMonitor] = None) -> None:
        self.wave_filter = wave_filter
        self.monitor = monitor
        self.estimate: Optional["Estimate"] = None
        self._period_ns = int(round(wave_filter.params.sample_period * 1e9))
        self._last_ns: Optional[int] = None
        self._steering = 0.0
        self.compass_ns: Optional[int] = None  # stamp of the compass's last value

    def measure(self, stamp_ns: int, heading: Optional[float], rate: Optional[float], steering: float) -> Optional[tuple[float, float]]:
        """One control period: the low-frequency heading [rad, unwrapped] and yaw rate [rad/s] at ``stamp_ns``.

        Parameters
        ----------
        stamp_ns : int
            The measurement's time [ns]; the filter predicts over the control periods since the last.
        heading, rate : float or None
            What the compass [rad, any 2 pi range] and the rate-of-turn sensor [rad/s] give now; None: no new value.
        steering : float
            The steering angle now [rad]: the filter's input over the coming period.

        Returns
        -------
        (heading, yaw rate) or None
            None until the compass has given a first heading.
        """
        wf = self.wave_filter
        if self._last_ns is not None and stamp_ns <= self._last_ns:  # not after the last: the estimate stays
            return float(wf.heading(self.estimate)[()]), float(wf.yaw_rate(self.estimate)[()])
        if self.estimate is None:
            if heading is None:
                return None
            self.estimate = wf.start(heading, 0.0 if rate is None else rate)
        periods = 1 if self._last_ns is None else max(1, int(round((stamp_ns - self._last_ns) / self._period_ns)))
        if heading is not None:
            self.compass_ns = stamp_ns
        if self.monitor is not None and self.monitor.step(heading, rate, periods):
            heading = None  # the compass in doubt: the rate sensor's integral steers
        if self._last_ns is not None:
            for _ in range(periods):  # a missed message: predict through it
                self.estimate = wf.predict(self.estimate, self._steering)
        self.estimate = wf.update(self.estimate, heading, rate)
        self._last_ns = stamp_ns
        self._steering = steering
        return float(wf.heading(self.estimate)[()]), float(wf.yaw_rate(self.estimate)[()])


def build_filter(settings: Optional[WaveFilterSettings], suite, sample_period: float,
                 sea_peak: Optional[float] = None) -> Optional[HeadingFilter]:
    """The heading filter of an autopilot's ``wave_filter`` settings on a sensor suite's compass and rate sensor, or None.

    Parameters
    ----------
    settings : WaveFilterSettings or None
        None: no filter (the autopilot reads the instruments directly).
    suite : ship_sensors.suite.SensorSuite
        The measurement noises are its heading and rate-of-turn channels' stationary stds (white noise,
        drift and quantisation together).
    sample_period : float
        Control period [s].
    sea_peak : float, optional
        The run's sea at encounter [rad/s] (:func:`sea_peak_frequency`); None: calm.
    """
    from ship_sensors.wave_filter import WaveFilter

    if settings is None:
        return None
    params = settings.params(sample_period, suite.heading.heading.errors().std, suite.rate_of_turn.rate.errors().std, sea_peak)
    return HeadingFilter(WaveFilter(params), HeadingMonitor(settings.monitor_window, settings.monitor_limit, sample_period))
