"""The ore carrier's random yaw-rate disturbance r_d of paper 1, eq. 3: a scenario's sea for the Nomoto model.

Paper 1 (Ahn et al. 2009) drives the gyro heading with ``psi' = r + r_d`` (eq. 3), r_d a random
yaw rate. It is modelled here as a first-order Gauss-Markov process realised, for a seed, as a
deterministic sum of harmonics with random phases (:mod:`ship_sim.signals`), so a run repeats to the
bit. The model (:class:`ship_sim.ore_carrier.OreCarrier`) takes the realised signal; a scenario, and
the plant's run-time parameters, set the process.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ship_base.config import setting
from ship_base.units import DEG
from ship_sim.signals import HarmonicSum, gauss_markov_spectrum, random_phase_process


@dataclass(frozen=True)
class YawDisturbance:
    """Random yaw-rate disturbance r_d of eq. 3: first-order Gauss-Markov, seeded.

    Attributes
    ----------
    std : float
        Standard deviation of r_d [rad/s] (YAML ``std_deg_s``).
    correlation_time : float
        Correlation time of the process [s].
    components : int
        Number of harmonics approximating it.
    """

    std: float = setting("std_deg_s", scale=DEG, lo=0.0, hi=5.0, expect="a yaw-rate std in deg/s")
    correlation_time: float = setting("correlation_time_s", lo=0.0, lo_open=True, expect="a positive time in s", default=20.0)
    components: int = setting("components", lo=1, hi=100000, default=400)

    def realise(self, seed: int) -> HarmonicSum:
        """The disturbance signal for ``seed`` as a deterministic function of time."""
        rng = np.random.default_rng(seed)
        spec = gauss_markov_spectrum(self.std, self.correlation_time)
        # 50/tau holds >99% of the variance of this spectrum; the rest is cut off.
        return random_phase_process(spec, 0.0, 50.0 / self.correlation_time, self.components, rng)
