"""Tabulated Persson closures: built once per roughness, cached on disk, evaluated fast.

A ``ClosureTable`` holds ln p_cont, ln A/A0 and phi_p (Bruggeman) at ``n`` nodes uniform in
ln u, from u at A/A0 = 0.8 up to u at p = 1e-12 E*. Between nodes each is a cubic Hermite
polynomial in ln u with PCHIP (Fritsch-Carlson) node slopes, so it is monotone like the data and
its derivative is the exact derivative of what is evaluated (consistent Newton Jacobians).
Outside: below the table ln p and ln A continue linearly in ln u (power laws, A capped at 1) and
phi_p stays 0; above it ln p and ln A continue linearly in u (the exponential tail of eq. (8))
and 1 - phi_p decays as the power of u that matches the last node's slope.

Tables are cached as .npz files in ``$TREADSIM_CACHE`` (default ``~/.cache/treadsim``), named by
a SHA-256 of everything they are computed from, so a study never recomputes a roughness.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

from . import contact, flowfactor
from .roughness import Spectrum

TABLE_VERSION = 3
"""Bump when the tabulated physics changes: old cache files are then ignored."""

TOP_PRESSURE = 1e-12
"""p/E* at the largest tabulated separation."""

BOTTOM_AREA = 0.8
"""A/A0 at the smallest tabulated separation."""


def cache_dir() -> Path:
    """Folder of the cached tables: $TREADSIM_CACHE, else ~/.cache/treadsim."""
    return Path(os.environ.get("TREADSIM_CACHE") or Path.home() / ".cache" / "treadsim")


class HermiteLogTable:
    """y(ln u) on uniform nodes, piecewise cubic Hermite with PCHIP slopes, continued linearly
    in ln u beyond both ends.

    Args:
        x: uniform nodes of ln u (u in m).
        y: values at the nodes.
    """

    def __init__(self, x: np.ndarray, y: np.ndarray):
        self.x0, self.dx, self.n = float(x[0]), float(x[1] - x[0]), x.size
        self.y = np.asarray(y, dtype=float)
        self.d = PchipInterpolator(x, self.y).derivative()(x)
        y0, y1 = self.y[:-1], self.y[1:]
        d0, d1 = self.d[:-1] * self.dx, self.d[1:] * self.dx
        dy = y1 - y0
        inner = np.stack([y0, d0, 3 * dy - 2 * d0 - d1, d0 + d1 - 2 * dy], axis=1)
        # rows: below (origin at node -1), the n - 1 intervals, above (origin at node n - 1);
        # in row r the local coordinate is t = s + 1 - r, s = (ln u - x0)/dx
        below = [self.y[0] - d0[0], d0[0], 0.0, 0.0]
        above = [self.y[-1], d1[-1], 0.0, 0.0]
        self.coef = [np.ascontiguousarray(c) for c in np.vstack([below, inner, above]).T]

    def rows(self, lnu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, t) of each point; row n marks points above the table, row 0 below it. A
        NaN (the log of a Newton iterate's u <= 0) is no row: its lookup fails and the solve
        with it (numpy's warnings about it are not printed: the solver reports the failure)."""
        s1 = lnu * (1.0 / self.dx)
        s1 += 1.0 - self.x0 / self.dx
        with np.errstate(invalid="ignore"):
            row = np.clip(s1, 0.0, self.n).astype(np.intp)
        s1 -= row
        return row, s1

    def value(self, row: np.ndarray, t: np.ndarray) -> np.ndarray:
        """y at the located points."""
        c0, c1, c2, c3 = (c.take(row) for c in self.coef)
        return self._horner(c0, c1, c2, c3, t)

    def value_and_slope(self, row: np.ndarray, t: np.ndarray):
        """(y, dy/d(ln u)) at the located points."""
        c0, c1, c2, c3 = (c.take(row) for c in self.coef)
        slope = 3.0 * c3
        slope *= t
        slope += 2.0 * c2
        slope *= t
        slope += c1
        slope *= 1.0 / self.dx
        return self._horner(c0, c1, c2, c3, t), slope

    @staticmethod
    def _horner(c0, c1, c2, c3, t):
        """c0 + t (c1 + t (c2 + t c3)), in place in c3."""
        c3 *= t
        c3 += c2
        c3 *= t
        c3 += c1
        c3 *= t
        c3 += c0
        return c3

    @property
    def top(self) -> tuple[float, float, float]:
        """(ln u, y, dy/dlnu) at the last node."""
        return self.x0 + self.dx * (self.n - 1), self.y[-1], self.d[-1]


def _exp_of_log(tab: HermiteLogTable, u: np.ndarray, derivative: bool, cap: float | None = None):
    """exp(y) (or its u-derivative), y extrapolated as documented in the module."""
    shape = np.shape(u)
    u = np.ravel(u)
    with np.errstate(invalid="ignore", divide="ignore"):  # u <= 0: see HermiteLogTable.rows
        row, t = tab.rows(np.log(u))
    y, der = tab.value_and_slope(row, t) if derivative else (tab.value(row, t), None)
    above = np.flatnonzero(row == tab.n)
    xb, yb, db = tab.top
    ub = np.exp(xb)
    if above.size:  # the exponential tail: linear in u
        y[above] = yb + db / ub * (u[above] - ub)
    val = np.exp(y, out=y)
    if not derivative:
        if cap is not None:
            np.minimum(val, cap, out=val)
        return val.reshape(shape)
    der /= u
    if above.size:
        der[above] = db / ub
    der *= val
    if cap is not None:
        der[val > cap] = 0.0
    return der.reshape(shape)


class TabulatedContact:
    """Persson p_cont(u) (Pa) and A/A0(u) from a table."""

    def __init__(self, pressure: HermiteLogTable, area: HermiteLogTable):
        self._p, self._a = pressure, area

    def pressure(self, u):
        return _exp_of_log(self._p, u, False)

    def pressure_derivative(self, u):
        return _exp_of_log(self._p, u, True)

    def area(self, u):
        return _exp_of_log(self._a, u, False, cap=1.0)


class TabulatedFlowFactor:
    """Bruggeman phi_p(u) from a table."""

    def __init__(self, phi: HermiteLogTable):
        self._t = phi

    def _eval(self, u, derivative: bool):
        shape = np.shape(u)
        u = np.ravel(u)
        with np.errstate(invalid="ignore", divide="ignore"):  # u <= 0: HermiteLogTable.rows
            row, t = self._t.rows(np.log(u))
        if derivative:
            out = self._t.value_and_slope(row, t)[1]
            out /= u
            out[row == 0] = 0.0
        else:
            out = self._t.value(row, t)
            out[row == 0] = self._t.y[0]
        above = np.flatnonzero(row == self._t.n)
        if above.size:  # 1 - phi = (1 - phi_end) (u_end/u)^m, m from the end slope
            xb, yb, db = self._t.top
            m = db / max(1.0 - yb, 1e-300)
            rm = (np.exp(xb) / u[above]) ** m
            out[above] = m * (1.0 - yb) * rm / u[above] if derivative else 1.0 - (1.0 - yb) * rm
        return out.reshape(shape)

    def value(self, u):
        return self._eval(u, False)

    def derivative(self, u):
        return self._eval(u, True)


class ClosureTable:
    """Nodes ln u and ln p_cont, ln A/A0, phi_p of one spectrum and E*, plus beta and u0."""

    def __init__(self, lnu, lnp, lna, phi, scalars: dict):
        self.lnu, self.lnp, self.lna, self.phi = lnu, lnp, lna, phi
        self.scalars = scalars
        self.beta, self.u0_m = scalars["beta_computed"], scalars["u0_computed_m"]
        self.beta_fitted, self.u0_fitted_m = scalars["beta_fitted"], scalars["u0_fitted_m"]

    @classmethod
    def build(cls, spectrum: Spectrum, effective_modulus: float, points: int) -> "ClosureTable":
        """Compute the table (no cache): Persson u(p), A/A0(p), then P(u) and Bruggeman."""
        curve = contact.PerssonCurve(spectrum, effective_modulus)
        order = np.argsort(curve.u)  # u decreases with p; zero separations are dropped
        u, p, a = curve.u[order], curve.p[order], curve.area[order]
        keep = u > 0
        u, p, a = u[keep], p[keep], a[keep]
        u_top = np.interp(np.log(TOP_PRESSURE * effective_modulus), np.log(p[::-1]), u[::-1])
        u_bottom = np.interp(BOTTOM_AREA, a[::-1], u[::-1])
        lnu = np.linspace(np.log(u_bottom), np.log(u_top), points)
        lnp = np.interp(lnu, np.log(u), np.log(p))
        lna = np.interp(lnu, np.log(u), np.log(a))
        dist = flowfactor.SeparationDistribution(curve)
        phi = dist.flow_factor(np.exp(lnp), np.exp(lnu))
        scalars = {"beta_computed": curve.beta, "u0_computed_m": curve.u0,
                   "beta_fitted": curve.beta_fitted, "u0_fitted_m": curve.u0_fitted,
                   "fit_window_p_over_estar": list(contact.FIT_WINDOW), "gamma": curve.gamma,
                   "percolation_area_ratio": flowfactor.PERCOLATION_AREA,
                   "table_points": points, "table_separation_range_m": [u_bottom, u_top]}
        return cls(lnu, lnp, lna, phi, scalars)

    def contact(self) -> TabulatedContact:
        return TabulatedContact(HermiteLogTable(self.lnu, self.lnp),
                                HermiteLogTable(self.lnu, self.lna))

    def flow_factor(self) -> TabulatedFlowFactor:
        return TabulatedFlowFactor(HermiteLogTable(self.lnu, self.phi))

    def describe(self) -> dict:
        """beta and u0 (computed from C(q), fitted to the tail) and the table's settings."""
        return dict(self.scalars)

    def save(self, path: Path) -> None:
        """Write atomically (several ranks may build the same table)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, lnu=self.lnu, lnp=self.lnp, lna=self.lna, phi=self.phi,
                     scalars=json.dumps(self.scalars))
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: Path) -> "ClosureTable":
        with np.load(path) as z:
            return cls(z["lnu"], z["lnp"], z["lna"], z["phi"], json.loads(str(z["scalars"])))


def table_key(spectrum: Spectrum, effective_modulus: float, points: int) -> str:
    """SHA-256 of the inputs and the settings of the tabulated physics."""
    h = hashlib.sha256()
    h.update(json.dumps([TABLE_VERSION, effective_modulus, points, contact.GAMMA,
                         list(contact.FIT_WINDOW), flowfactor.PERCOLATION_AREA, TOP_PRESSURE,
                         BOTTOM_AREA]).encode())
    h.update(np.ascontiguousarray(spectrum.q, dtype=float).tobytes())
    h.update(np.ascontiguousarray(spectrum.C, dtype=float).tobytes())
    return h.hexdigest()


def closure_table(spectrum: Spectrum, effective_modulus: float, points: int,
                  use_cache: bool = True) -> ClosureTable:
    """The table of a spectrum and E* (Pa) with ``points`` nodes, from the cache if there."""
    path = cache_dir() / f"closures-{table_key(spectrum, effective_modulus, points)}.npz"
    if use_cache and path.is_file():
        try:
            return ClosureTable.load(path)
        except (OSError, ValueError, KeyError):
            pass  # a damaged cache file is rebuilt below
    table = ClosureTable.build(spectrum, effective_modulus, points)
    if use_cache:
        try:
            table.save(path)
        except OSError:
            pass  # an unwritable cache costs time, not correctness
    return table
