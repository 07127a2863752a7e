"""Rivlin's exact solution: inflation and extension of a thick closed neo-Hookean tube.

An independent reference for the 3D solver and for :mod:`clce_fem.reduced.thickwall` (which
minimises an energy numerically); here everything follows from the equilibrium equations in closed
form.

Kinematics (incompressible, axisymmetric, far from the ends). A point at reference radius
``R`` (``A = Rin <= R <= B = Rout``) and height ``Z`` goes to radius ``r`` and height
``z = lam Z`` with

    r^2 = a^2 + (R^2 - A^2)/lam,   i.e.   R^2 = lam r^2 + c,   c = A^2 - lam a^2,

``a`` the deformed inner radius (mm). Principal stretches: ``lam_z = lam``,
``lam_theta = r/R``, ``lam_r = R/(lam r)`` (their product is 1).

Neo-Hookean Cauchy stress ``sigma_i = mu lam_i^2 - q``. The radial equilibrium equation
``d sigma_r/dr + (sigma_r - sigma_theta)/r = 0`` with ``sigma_r(a) = -P`` and
``sigma_r(b) = 0`` gives the pressure (kPa)

    P = mu int_a^b (lam_theta^2 - lam_r^2) dr/r
      = mu [ ln(B a/(A b))/lam + c (1/b^2 - 1/a^2)/(2 lam^2) ],

(``int r/R^2 dr = ln(R)/lam`` and ``int R^2/(lam^2 r^3) dr = ln(r)/lam - c/(2 lam^2 r^2)``).
The axial force carried by the wall, ``N = 2 pi int_a^b sigma_z r dr``, follows from
``sigma_z = sigma_r + mu (lam_z^2 - lam_r^2)`` and one integration by parts of the radial
equation (``int 2 r sigma_r dr = P a^2 - int (sigma_theta - sigma_r) r dr``):

    N = P pi a^2 + pi mu int_a^b (2 lam_z^2 - lam_theta^2 - lam_r^2) r dr
      = P pi a^2 + pi mu [ (b^2 - a^2)(lam^2 - 1/lam) + c ln(B a/(A b))/lam^2 ].

A closed tube carries the pressure on its end cap, ``N = P pi a^2 + f`` (``f`` the tip dead
load, mN), so the *reduced axial force* ``N - P pi a^2`` equals ``f``. Given ``P`` and ``f`` the
two equations fix ``(a, lam)``; on the inflation branch ``P`` rises with ``a`` up to a pressure
maximum (the limit point, ballooning), located here by a bounded scalar maximisation.

Stored energy per unit reference length, ``pi mu int_A^B (lam^2 + lam_theta^2 + lam_r^2 - 3)
R dR`` (uJ/mm), is given for the work-energy check (``int P dV = stored energy`` along the
path for ``f = 0``). Units: mm, kPa, mN, uJ.

Examples
--------
>>> from clce_fem.reduced.rivlin import Tube
>>> a, p_max = Tube(A=0.5, B=0.85, mu=350.0).limit_point()
>>> round(a, 4), round(p_max, 2)  # ballooning: inner radius (mm) and pressure (kPa)
(0.965, 139.11)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar


@dataclass(frozen=True)
class Tube:
    """A closed neo-Hookean tube, far from its ends.

    Parameters
    ----------
    A, B : float
        Inner and outer reference radii (mm).
    mu : float
        Shear modulus (kPa).

    Examples
    --------
    >>> from clce_fem.reduced.rivlin import Tube
    >>> Tube(A=0.5, B=0.85, mu=350.0)
    Tube(A=0.5, B=0.85, mu=350.0)
    """

    A: float
    B: float
    mu: float

    def outer_radius(self, a: float, lam: float) -> float:
        """Deformed outer radius ``b = sqrt(a^2 + (B^2 - A^2)/lam)``.

        Parameters
        ----------
        a : float
            Deformed inner radius (mm).
        lam : float
            Axial stretch (-).

        Returns
        -------
        float
            ``b`` (mm).

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> round(tube.outer_radius(0.6, 1.0), 4)
        0.9124
        """
        return math.sqrt(a * a + (self.B**2 - self.A**2) / lam)

    def pressure(self, a: float, lam: float) -> float:
        """Gauge pressure that holds inner radius ``a`` at axial stretch ``lam``.

        Parameters
        ----------
        a : float
            Deformed inner radius (mm).
        lam : float
            Axial stretch (-).

        Returns
        -------
        float
            ``P`` (kPa).

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> round(tube.pressure(0.5, 1.0), 10), round(tube.pressure(0.6, 1.0), 3)
        (0.0, 69.361)
        """
        b, c = self.outer_radius(a, lam), self.A**2 - lam * a * a
        return self.mu * (math.log(self.B * a / (self.A * b)) / lam
                          + c * (1 / b**2 - 1 / a**2) / (2 * lam**2))

    def reduced_axial_force(self, a: float, lam: float) -> float:
        """The axial force of the wall less the cap's pressure force, ``N - P pi a^2``.

        Parameters
        ----------
        a : float
            Deformed inner radius (mm).
        lam : float
            Axial stretch (-).

        Returns
        -------
        float
            Force (mN); a closed tube in equilibrium carries its tip load here.

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> round(tube.reduced_axial_force(0.6, 1.0), 3)  # < 0: held at lam = 1 it pulls
        -13.482
        """
        b, c = self.outer_radius(a, lam), self.A**2 - lam * a * a
        return math.pi * self.mu * ((b * b - a * a) * (lam**2 - 1 / lam)
                                    + c * math.log(self.B * a / (self.A * b)) / lam**2)

    def stretch(self, a: float, tip_load: float = 0.0) -> float:
        """Axial stretch of the closed tube: the root of ``N - P pi a^2 = tip_load``.

        Parameters
        ----------
        a : float
            Deformed inner radius (mm).
        tip_load : float, default 0.0
            Dead load on the cap (mN).

        Returns
        -------
        float
            ``lam`` (-), bracketed (the force rises with ``lam``).

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> round(tube.stretch(0.6), 4), round(tube.stretch(0.5, tip_load=5.886), 4)
        (1.009, 1.0038)
        """
        f = lambda lam: self.reduced_axial_force(a, lam) - tip_load  # noqa: E731
        lo, hi = 0.2, 5.0
        while f(lo) > 0:
            lo /= 2
        while f(hi) < 0:
            hi *= 2
        return brentq(f, lo, hi, xtol=1e-15, rtol=1e-15)

    def path_pressure(self, a: float, tip_load: float = 0.0) -> float:
        """Pressure along the closed-tube inflation path, parametrised by the inner radius.

        Parameters
        ----------
        a : float
            Deformed inner radius (mm).
        tip_load : float, default 0.0
            Dead load on the cap (mN).

        Returns
        -------
        float
            ``P`` (kPa) at the stretch :meth:`stretch` gives.

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> round(tube.path_pressure(0.6), 3)
        70.116
        """
        return self.pressure(a, self.stretch(a, tip_load))

    def limit_point(self, tip_load: float = 0.0) -> tuple[float, float]:
        """The pressure maximum of the inflation path (ballooning).

        Parameters
        ----------
        tip_load : float, default 0.0
            Dead load on the cap (mN).

        Returns
        -------
        tuple of float
            ``(a, P_max)``: inner radius (mm) and pressure (kPa).

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> [round(x, 2) for x in tube.limit_point()]
        [0.97, 139.11]
        """
        res = minimize_scalar(lambda a: -self.path_pressure(a, tip_load),
                              bounds=(self.A * 1.0001, 20 * self.A), method="bounded",
                              options={"xatol": 1e-10 * self.A})
        return float(res.x), -float(res.fun)

    def inner_radius(self, P: float, tip_load: float = 0.0) -> float:
        """Inner radius on the stable (rising) branch at pressure ``P``.

        Parameters
        ----------
        P : float
            Gauge pressure (kPa), at most the limit point's (else ``ValueError``).
        tip_load : float, default 0.0
            Dead load on the cap (mN).

        Returns
        -------
        float
            ``a`` (mm).

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> round(tube.inner_radius(50.0), 4)
        0.5652
        >>> tube.inner_radius(500.0)
        Traceback (most recent call last):
            ...
        ValueError: P = 500.0 kPa is above the limit point 139.107 kPa
        """
        a_max, p_max = self.limit_point(tip_load)
        if P > p_max:
            raise ValueError(f"P = {P!r} kPa is above the limit point {p_max:.6g} kPa")
        if P == p_max:
            return a_max
        if tip_load == 0.0 and P == 0.0:
            return self.A
        lo = 0.5 * self.A  # below the unloaded bore: a tip load alone shrinks it
        return brentq(lambda a: self.path_pressure(a, tip_load) - P, lo, a_max,
                      xtol=1e-15, rtol=1e-15)

    def stored_energy(self, a: float, lam: float, n: int = 64) -> float:
        """Strain energy per unit reference length, by Gauss-Legendre quadrature in ``R``.

        Parameters
        ----------
        a : float
            Deformed inner radius (mm).
        lam : float
            Axial stretch (-).
        n : int, default 64
            Quadrature points.

        Returns
        -------
        float
            Energy (uJ/mm).

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> round(tube.stored_energy(0.6, 1.0), 4)
        13.4817
        """
        x, w = np.polynomial.legendre.leggauss(n)
        R = self.A + 0.5 * (self.B - self.A) * (x + 1)
        r = np.sqrt(a * a + (R**2 - self.A**2) / lam)
        i1 = lam**2 + (r / R) ** 2 + (R / (lam * r)) ** 2
        return float(math.pi * self.mu * np.sum(w * (i1 - 3) * R) * 0.5 * (self.B - self.A))

    def state(self, P: float, tip_load: float = 0.0) -> dict[str, float]:
        """The far-field state at pressure ``P``.

        Parameters
        ----------
        P : float
            Gauge pressure (kPa), below the limit point.
        tip_load : float, default 0.0
            Dead load on the cap (mN).

        Returns
        -------
        dict of str to float
            ``pressure_kPa``; radii ``a, b`` and ``thickness`` (mm); ``lam``; the strains under
            :mod:`clce_fem.fem.measure`'s names; ``volume_per_length`` (mm^2) and
            ``energy_per_length`` (uJ/mm).

        Examples
        --------
        >>> from clce_fem.reduced.rivlin import Tube
        >>> tube = Tube(A=0.5, B=0.85, mu=350.0)
        >>> state = tube.state(50.0)
        >>> round(state["diameter_strain"], 4), round(state["length_strain"], 4)
        (0.0457, 0.0039)
        """
        a = self.inner_radius(P, tip_load)
        lam = self.stretch(a, tip_load)
        b = self.outer_radius(a, lam)
        return {"pressure_kPa": P, "a": a, "b": b, "lam": lam, "thickness": b - a,
                "length_strain": lam - 1, "diameter_strain": b / self.B - 1,
                "thickness_ratio": (b - a) / (self.B - self.A),
                "volume_per_length": math.pi * a * a * lam,
                "energy_per_length": self.stored_energy(a, lam)}
