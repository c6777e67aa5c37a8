"""The BEM hydrodynamic database of the cruise ship: load, validate, interpolate.

The database (written by ``scripts/compute_hydrodynamics.py`` with Capytaine, committed in
``config/hydro/``) is an ``.npz`` with, in NED body axes about the origin amidships at the waterline,
DOF order (sway, roll, yaw):

=================  =====================  ==============================================================
key                shape                  meaning
=================  =====================  ==============================================================
omega              (n_w,)                 wave frequencies, increasing [rad/s]
added_mass         (n_w, 3, 3)            a_ij(omega) of eqs. 1-3 [kg, kg m, kg m^2]
damping            (n_w, 3, 3)            potential radiation damping b_ij(omega) [kg/s, kg m/s, kg m^2/s]
added_mass_inf     (3, 3)                 a_ij(infinity), for Cummins' equation
directions         (n_d,)                 wave propagation direction relative to the bow, clockwise [rad]
froude_krylov      (n_d, n_w, 3) complex  Froude-Krylov force per metre of wave amplitude [N/m, N m/m]
diffraction        (n_d, n_w, 3) complex  diffraction force per metre of wave amplitude
hull_hash          ()                     :attr:`HullParams.geometry_hash` of the hull it was computed for
format_version     ()                     :data:`FORMAT_VERSION`
provenance         ()                     JSON text: mesh, Capytaine version, parameters
=================  =====================  ==============================================================

Complex amplitudes follow ``Re(X exp(+i w t))`` for a wave whose elevation at the origin is
``a cos(w t)``: the excitation is ``|X| a cos(w t + arg X)``.

Following (0) and head (180 deg) seas come from symmetry, not from the solver: a hull symmetric
port-starboard (the mesh's ``xOz`` symmetry in the provenance) meets a wave along its centreplane
with a pressure field symmetric about it, so the antisymmetric loads sway, roll and yaw are exactly
zero in linear theory. :func:`load_database` adds those two directions with zero excitation
(:func:`with_symmetric_headings`) when the solver's file stops short of them; between 150 and 180
deg (and 0 and 30) the excitation is interpolated linearly towards zero like any other direction.
Directions the file holds are untouched: beam-sea excitation is bit-identical.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

DOFS = ("sway", "roll", "yaw")
FORMAT_VERSION = 1
_KEYS = ("omega", "added_mass", "damping", "added_mass_inf", "directions", "froude_krylov", "diffraction", "hull_hash", "format_version", "provenance")


class HydroDatabaseError(ValueError):
    """The hydrodynamic database is missing, unreadable, inconsistent or for another hull."""


class FrequencyRangeError(ValueError):
    """A frequency (or direction) lies outside the range the database covers."""


def save_database(path: str | Path, *, omega, added_mass, damping, added_mass_inf, directions, froude_krylov, diffraction, hull_hash: str, provenance: dict) -> None:
    """Write a database file (used by ``scripts/compute_hydrodynamics.py``)."""
    np.savez_compressed(
        Path(path), omega=np.asarray(omega, float), added_mass=np.asarray(added_mass, float), damping=np.asarray(damping, float),
        added_mass_inf=np.asarray(added_mass_inf, float), directions=np.asarray(directions, float),
        froude_krylov=np.asarray(froude_krylov, complex), diffraction=np.asarray(diffraction, complex),
        hull_hash=np.array(hull_hash), format_version=np.array(FORMAT_VERSION), provenance=np.array(json.dumps(provenance)),
    )


@dataclass(frozen=True, eq=False)
class HydroDatabase:
    """Frequency-dependent hydrodynamic coefficients of one hull (see the module docstring).

    Use :func:`load_database`; the constructor validates shapes and physics.
    """

    omega: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray
    added_mass_inf: np.ndarray
    directions: np.ndarray
    froude_krylov: np.ndarray
    diffraction: np.ndarray
    hull_hash: str
    provenance: dict
    source: str = "<memory>"

    def __post_init__(self) -> None:
        w, src = self.omega, self.source
        n_w, n_d = w.size, self.directions.size
        if w.ndim != 1 or n_w < 4 or not np.all(np.diff(w) > 0) or w[0] <= 0:
            raise HydroDatabaseError(f"{src}: expected omega strictly increasing, positive, with >= 4 points; found shape {w.shape}")
        for name, shape in (("added_mass", (n_w, 3, 3)), ("damping", (n_w, 3, 3)), ("added_mass_inf", (3, 3)),
                            ("froude_krylov", (n_d, n_w, 3)), ("diffraction", (n_d, n_w, 3))):
            arr = getattr(self, name)
            if arr.shape != shape:
                raise HydroDatabaseError(f"{src}: {name} has shape {arr.shape}, expected {shape} for {n_w} frequencies and {n_d} directions")
            if not np.all(np.isfinite(arr)):
                raise HydroDatabaseError(f"{src}: {name} contains NaN or infinite values")
        if np.any(np.diagonal(self.added_mass, axis1=1, axis2=2) <= 0) or np.any(np.diag(self.added_mass_inf) <= 0):
            raise HydroDatabaseError(f"{src}: diagonal added mass must be positive")
        if np.any(np.diagonal(self.damping, axis1=1, axis2=2) < -1e-6 * np.abs(self.damping).max()):
            raise HydroDatabaseError(f"{src}: diagonal radiation damping must be non-negative")

    @property
    def omega_min(self) -> float:
        return float(self.omega[0])

    @property
    def omega_max(self) -> float:
        return float(self.omega[-1])

    def check_frequency(self, omega: np.ndarray | float, what: str = "frequency") -> np.ndarray:
        """Return ``omega`` as an array, raising :class:`FrequencyRangeError` if outside the database."""
        w = np.asarray(omega, dtype=float)
        lo, hi = self.omega_min, self.omega_max
        bad = (w < lo - 1e-9) | (w > hi + 1e-9) | ~np.isfinite(w)
        if np.any(bad):
            raise FrequencyRangeError(f"{what} {np.atleast_1d(w)[np.atleast_1d(bad)][0]!r} rad/s is outside the hydrodynamic database range [{lo:g}, {hi:g}] rad/s ({self.source})")
        return w

    def _spline(self, name: str) -> CubicSpline:
        cache = self.__dict__.setdefault("_splines", {})
        if name not in cache:
            cache[name] = CubicSpline(self.omega, getattr(self, name), axis=0 if name in ("added_mass", "damping") else 1)
        return cache[name]

    def a(self, omega: np.ndarray | float) -> np.ndarray:
        """Added mass a_ij(omega), shape ``omega.shape + (3, 3)`` (cubic spline in omega)."""
        return self._spline("added_mass")(self.check_frequency(omega))

    def b(self, omega: np.ndarray | float) -> np.ndarray:
        """Radiation damping b_ij(omega), shape ``omega.shape + (3, 3)``."""
        return self._spline("damping")(self.check_frequency(omega))

    def excitation(self, omega: np.ndarray | float, direction: float) -> np.ndarray:
        """Total wave excitation (Froude-Krylov + diffraction) per metre of wave amplitude.

        Parameters
        ----------
        omega : array_like
            Wave (absolute) frequency [rad/s]; the zero-speed transfer function is used at the
            wave frequency (the usual strip/panel-theory approximation at forward speed).
        direction : float
            Propagation direction relative to the bow, clockwise [rad] (pi/2: beam sea from port).
            Linear interpolation between the database directions.

        Returns
        -------
        ndarray, complex, shape ``omega.shape + (3,)`` [N/m, N m/m, N m/m]
        """
        w = self.check_frequency(omega)
        d = self.directions
        if not (d[0] - 1e-9 <= direction <= d[-1] + 1e-9):
            raise FrequencyRangeError(f"wave direction {np.degrees(direction):.1f} deg is outside the database directions [{np.degrees(d[0]):g}, {np.degrees(d[-1]):g}] deg ({self.source})")
        total = self._spline("froude_krylov")(w) + self._spline("diffraction")(w)  # (n_d, ..., 3)
        if d.size == 1:
            return total[0]
        k = int(np.clip(np.searchsorted(d, direction) - 1, 0, d.size - 2))
        s = (direction - d[k]) / (d[k + 1] - d[k])
        return (1.0 - s) * total[k] + s * total[k + 1]


#: Provenance ``mesh.symmetry`` value of a port-starboard symmetric hull (Capytaine's ``xOz`` plane).
PORT_STARBOARD = "xOz"


def with_symmetric_headings(db: HydroDatabase) -> HydroDatabase:
    """``db`` with following (0) and head (pi) seas added at zero excitation, where it lacks them.

    Only for a port-starboard symmetric hull (``provenance["mesh"]["symmetry"] == "xOz"``): there a
    wave along the centreplane has no sway, roll or yaw excitation (module docstring). Any other
    database is returned unchanged. The added directions are recorded in
    ``provenance["symmetric_headings_deg"]``.
    """
    if (db.provenance.get("mesh") or {}).get("symmetry") != PORT_STARBOARD:
        return db
    d = db.directions
    add_low, add_high = int(d[0] > 1e-12), int(d[-1] < np.pi - 1e-12)  # 0 or 1 direction added at each end
    if not (add_low or add_high):
        return db
    zero = np.zeros((1, db.omega.size, 3), dtype=complex)
    low, high = [zero] * add_low, [zero] * add_high

    def padded(x: np.ndarray) -> np.ndarray:
        return np.concatenate(low + [x] + high)

    dirs = np.concatenate([[0.0]] * add_low + [d] + [[np.pi]] * add_high)
    fk, dif = padded(db.froude_krylov), padded(db.diffraction)
    added = [0.0] * add_low + [180.0] * add_high
    return HydroDatabase(omega=db.omega, added_mass=db.added_mass, damping=db.damping, added_mass_inf=db.added_mass_inf, directions=dirs,
                         froude_krylov=fk, diffraction=dif, hull_hash=db.hull_hash,
                         provenance={**db.provenance, "symmetric_headings_deg": added}, source=db.source)


def load_database(path: str | Path, hull_hash: str | None = None, symmetric_headings: bool = True) -> HydroDatabase:
    """Load and validate a database file.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file.
    hull_hash : str, optional
        Expected :attr:`HullParams.geometry_hash`; a mismatch means the file belongs to another hull.
    symmetric_headings : bool
        Add following and head seas by symmetry (:func:`with_symmetric_headings`); False: the file's
        directions only.

    Raises
    ------
    HydroDatabaseError
        Missing file, truncated/corrupt file, missing keys, wrong version, inconsistent shapes or another hull.
    """
    p = Path(path)
    if not p.is_file():
        raise HydroDatabaseError(f"{p}: hydrodynamic database not found (compute it with scripts/compute_hydrodynamics.py)")
    try:
        with np.load(p, allow_pickle=False) as z:
            missing = [k for k in _KEYS if k not in z.files]
            if missing:
                raise HydroDatabaseError(f"{p}: not a hydrodynamic database, missing {', '.join(missing)}")
            data = {k: z[k] for k in _KEYS}
    except HydroDatabaseError:
        raise
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, KeyError) as exc:
        raise HydroDatabaseError(f"{p}: unreadable or truncated hydrodynamic database ({type(exc).__name__}: {exc})") from None
    if int(data["format_version"]) != FORMAT_VERSION:
        raise HydroDatabaseError(f"{p}: database format version {int(data['format_version'])}, expected {FORMAT_VERSION}")
    found_hash = str(data["hull_hash"])
    if hull_hash is not None and found_hash != hull_hash:
        raise HydroDatabaseError(f"{p}: database computed for hull {found_hash}, but the vessel's hull is {hull_hash} (recompute with scripts/compute_hydrodynamics.py)")
    db = HydroDatabase(
        omega=data["omega"], added_mass=data["added_mass"], damping=data["damping"], added_mass_inf=data["added_mass_inf"],
        directions=data["directions"], froude_krylov=data["froude_krylov"], diffraction=data["diffraction"],
        hull_hash=found_hash, provenance=json.loads(str(data["provenance"])), source=str(p),
    )
    return with_symmetric_headings(db) if symmetric_headings else db
