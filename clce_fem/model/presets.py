"""The paper's data in one place: Table 1 geometries, material parameters, helix profiles,
initial reflection wavelengths, the tip mass and the experimental observations.

Units: lengths mm, moduli and pressures kPa, forces mN, angles rad unless the name says deg,
wavelengths nm. Nothing else in the package repeats these numbers; everything reads them here.

Source: J. Ma, J. S. Biggins, F. Feng and Z. Yang, "Beyond mechanochromism: programmable
multimodal actuation in cholesteric liquid crystal elastomer hollow fibers" (CITATION.cff),
restated with the model in docs/model.md (its section 11 lists these values).

Examples
--------
>>> from clce_fem.model import presets
>>> presets.GEOMETRY["twisted"]
{'rin': 0.5, 'rout': 0.85, 'length': 15.0}
>>> presets.TIP_LOAD_MN
5.886
"""

from __future__ import annotations

import math

ALIGNMENTS: tuple[str, ...] = ("polydomain", "longitudinal", "circumferential", "twisted")
HANDS: tuple[str, ...] = ("right", "left")
#: Energy variants (clce_fem.model.gent): the paper's neo-classical energy, its Gent-type
#: finite-extensibility variant per helix sample, and the Gent transform of the helix average.
ENERGIES: tuple[str, ...] = ("neoclassical", "gent", "gent-averaged")
#: The energy at a material point: the pointwise one, or relaxed by laminates where it is not
#: rank-one convex (the microstructure the mesh cannot resolve).
RELAXATIONS: tuple[str, ...] = ("none", "laminate")
#: The energy of :func:`~clce_fem.model.params.make_case` and of every command: the relaxed one,
#: whose answer past the snap converges with the mesh (validation/REPORT.md, "One answer past
#: the snap"); ``none`` is the paper's pointwise energy (and a bare ``Material``'s).
DEFAULT_RELAXATION = "laminate"
#: How the solvers pass the end of a pressure-controlled branch (clce_fem.solvers.snap): "path"
#: follows the equilibrium path in volume to the landing state (the damped flow where it cannot),
#: "relax" the damped flow at once, "arc-length" the pressure arc length along the connected path.
SNAP_METHODS: tuple[str, ...] = ("path", "relax", "arc-length")
DEFAULT_SNAP: str = "path"
#: The load parameter of a whole run: the bore's pressure, or its enclosed volume (the pressure
#: then its multiplier; clce_fem.solvers.volume).
CONTROLS: tuple[str, ...] = ("pressure", "volume")

#: SNES line searches of the 3D solver (``SolverOptions.line_search``, ``--line-search``):
#: basic takes the full Newton step (one residual per iteration), cp minimises the energy along
#: it (two), bt backtracks on the residual norm. The default is basic: it reaches cp's states
#: sooner and bt fails the twisted tip-load step (benchmarks/RESULTS.md, line searches).
LINE_SEARCHES: tuple[str, ...] = ("basic", "cp", "bt")
DEFAULT_LINE_SEARCH: str = "basic"
#: Predictors of a pressure step (loading.StepControl.predictor): "secant" through the last two
#: converged states of the ramp (none on its first step), "tangent" the path's tangent dw/dP at
#: the last state (FibreProblem.pressure_tangent: one extra linear solve per step), "auto" the
#: tangent where there is no secant yet (a ramp's first step), else the secant. The default
#: stays the secant: no predictor wins on both the twisted and the circumferential fibre
#: (``python -m benchmarks.bench_linesearch --kinds basic,basic/tangent,basic/auto``).
PREDICTORS: tuple[str, ...] = ("secant", "tangent", "auto")
DEFAULT_PREDICTOR: str = "secant"

#: Polymer anisotropy r and non-ideality alpha (all samples), paper's theory section.
R_ANISOTROPY: float = 5.5
ALPHA: float = 0.05

#: Table 1 (mm): inner radius, outer radius, length.
GEOMETRY: dict[str, dict[str, float]] = {
    "polydomain": {"rin": 0.65, "rout": 1.10, "length": 16.0},
    "longitudinal": {"rin": 0.50, "rout": 0.85, "length": 18.0},
    "circumferential": {"rin": 1.15, "rout": 1.50, "length": 13.0},
    "twisted": {"rin": 0.50, "rout": 0.85, "length": 15.0},
}

#: Shear modulus mu (kPa) of model 1 per alignment; twisted depends on the twist density.
MU: dict[str, float] = {"polydomain": 350.0, "longitudinal": 350.0, "circumferential": 350.0,
                        "twisted": 370.0}
#: Twisted fibres: programmed twist density (deg/mm) -> shear modulus (kPa).
MU_TWISTED: dict[float, float] = {18.0: 370.0, 9.0: 400.0}
#: Model 2 (Theory-2): mu1 replaces mu, mu2 the anisotropic-modulus term (kPa).
MU1_MODEL2: float = 350.0
MU2_MODEL2: float = 122.5

#: Wobble amplitude delta (rad) of theta(s) = theta0 + delta sin(2 pi s), theory section.
#: (The main text quotes 0.05 for longitudinal and twisted; delta is a parameter.)
DELTA: dict[str, float] = {"polydomain": 0.0, "longitudinal": 0.15, "circumferential": 0.05,
                           "twisted": 0.2}
#: Mean angle theta0 (rad) between n0 and the fibre axis, for the untwisted alignments.
THETA0: dict[str, float] = {"longitudinal": 0.0, "circumferential": math.pi / 2}

#: Default programmed twist density of the twisted fibre (deg/mm).
TWIST_DENSITY_DEG_PER_MM: float = 18.0
#: Measured bias angles (rad) of the paper's twisted samples, keyed by twist density (deg/mm):
#: the theory section uses pi/12.2 (14.75 deg) and pi/28.1 (6.41 deg); the main text quotes
#: 14.7 and 6.4 deg. atan(Rout tau0) gives 14.9 and 7.6 deg for Rout = 0.85 mm.
BIAS_ANGLE_MEASURED: dict[float, float] = {18.0: math.pi / 12.2, 9.0: math.pi / 28.1}
#: The paper reports the bore flattening past this twist density (deg/mm).
TWIST_DENSITY_MAX_DEG_PER_MM: float = 18.0

#: Programming (paper's methods): the polydomain fibre is stretched to twice its length
#: (longitudinal), stretched and twisted (twisted), or a longitudinal fibre is inflated at 65 C
#: to its length minimum (circumferential); bond exchange relaxes ~80% of the stress of the
#: 20BDB network in 60 min (6 h are used).
PROGRAMMING_STRETCH: float = 2.0
STRESS_RELAXED_MEASURED: float = 0.8
#: protocol -> (fibre it starts from, fibre it makes)
PROTOCOLS: dict[str, tuple[str, str]] = {"stretch": ("polydomain", "longitudinal"),
                                         "stretch-twist": ("polydomain", "twisted"),
                                         "inflate": ("longitudinal", "circumferential")}
#: Measured order parameters of the programmed fibres (paper; twisted keyed by deg/mm).
ORDER_PARAMETER_MEASURED: dict[str, float] = {"longitudinal": 0.63, "circumferential": 0.60,
                                              "twisted9": 0.61, "twisted18": 0.58}

#: Initial Bragg reflection wavelengths (nm).
WAVELENGTH0_NM: dict[str, float] = {"polydomain": 608.0, "longitudinal": 655.0,
                                    "circumferential": 611.0, "twisted": 650.0}

#: Tip mass (g) of the iron clamp hung from the capped end, and standard gravity (m/s^2).
TIP_MASS_G: float = 0.6
GRAVITY: float = 9.81
#: Tip dead load (mN): 0.6e-3 kg * 9.81 m/s^2 = 5.886 mN.
TIP_LOAD_MN: float = TIP_MASS_G * 1e-3 * GRAVITY * 1e3

#: Default quasi-static pressure programme (kPa).
PRESSURE_STEP_KPA: float = 10.0
PRESSURE_MAX_KPA: dict[str, float] = {"polydomain": 120.0, "longitudinal": 140.0,
                                      "circumferential": 200.0, "twisted": 140.0}

#: Experimental observations (docs/model.md section 1): targets for comparison, never for fitting.
#: Strains are fractions; pressures kPa; wavelengths nm; angles deg (left-handed fibre signs).
OBSERVATIONS: dict[str, dict[str, float]] = {
    "polydomain": {"max_contraction": 0.17, "p_max_contraction_kPa": 80.0,
                   "diameter_strain_at_max_contraction": 0.44, "max_diameter_strain": 0.79,
                   "wavelength0_nm": 608.0, "wavelength_100kPa_nm": 424.0,
                   "max_wavelength_shift_nm": 223.0},
    "longitudinal": {"p_jump_kPa": 80.0, "contraction_after_jump": 0.50,
                     "diameter_strain_after_jump": 1.30, "max_diameter_strain": 1.65,
                     "wavelength_before_jump_nm": 655.0, "wavelength_after_jump_nm": 605.0,
                     "wavelength_final_nm": 497.0},
    "circumferential": {"p_final_kPa": 200.0, "length_strain_final": 0.14,
                        "diameter_strain_final": 0.25, "wavelength0_nm": 611.0,
                        "wavelength_final_nm": 453.0},
    # left-handed 18 deg/mm: -163 deg by ~80 kPa, snaps back by ~330 deg to +167 deg, 185 deg
    # at 140 kPa (right-handed fibres mirror the signs)
    "twisted": {"twist_before_jump_deg": -163.0, "p_jump_kPa": 80.0, "twist_reversal_deg": 330.0,
                "twist_after_jump_deg": 167.0, "twist_140kPa_deg": 185.0,
                "max_contraction": 0.48},
    "twisted9": {"twist_before_jump_deg": 213.0, "twist_reversal_deg": 206.0,
                 "max_contraction": 0.48},
}


def mu_default(alignment: str, model: int = 1) -> float:
    """The shear modulus of a fibre of ``alignment`` unless told (it follows no other value;
    the paper's per-sample fits come with the samples of :data:`SAMPLES`).

    Parameters
    ----------
    alignment : str
        One of :data:`ALIGNMENTS`.
    model : {1, 2}
        The energy; model 2 uses its own ``mu1`` (:data:`MU1_MODEL2`) for every alignment.

    Returns
    -------
    float
        Shear modulus ``mu`` (kPa).

    Examples
    --------
    >>> from clce_fem.model.presets import mu_default
    >>> mu_default("twisted"), mu_default("circumferential", model=2)
    (370.0, 350.0)
    """
    return MU1_MODEL2 if model == 2 else MU[alignment]


#: The paper's samples by name: each is an alignment with the paper's per-sample values
#: (the fitted modulus of model 1, the measured bias angle), applied only when the sample is
#: named (``make_case("twisted9")``, ``--sample twisted9``); any value given explicitly
#: overrides only itself. The alignments' names are samples too (their own defaults).
SAMPLES: dict[str, dict[str, object]] = {
    "polydomain": {"alignment": "polydomain"},
    "longitudinal": {"alignment": "longitudinal"},
    "circumferential": {"alignment": "circumferential"},
    "twisted": {"alignment": "twisted"},
    "twisted18": {"alignment": "twisted", "twist_density": 18.0, "mu": MU_TWISTED[18.0],
                  "theta0": BIAS_ANGLE_MEASURED[18.0]},
    "twisted9": {"alignment": "twisted", "twist_density": 9.0, "mu": MU_TWISTED[9.0],
                 "theta0": BIAS_ANGLE_MEASURED[9.0]},
}


def bias_angle(twist_density_deg_per_mm: float, rout: float) -> float:
    """Bias angle ``theta0`` of a twisted fibre: the mean director angle from the fibre axis.

    Parameters
    ----------
    twist_density_deg_per_mm : float
        Programmed twist density (deg/mm); its sign is ignored.
    rout : float
        Outer radius (mm).

    Returns
    -------
    float
        ``theta0 = atan(rout * tau0)`` (rad, ``>= 0``), ``tau0`` in rad/mm: the angle of
        the director at the outer surface to the axis after twisting, which the programme
        follows (the paper's measured angles come with its samples, :data:`SAMPLES`).

    Examples
    --------
    >>> import math
    >>> from clce_fem.model.presets import bias_angle
    >>> round(math.degrees(bias_angle(18.0, 0.85)), 2)  # the paper measured 14.75
    14.95
    >>> round(math.degrees(bias_angle(9.0, 1.0)), 2)  # atan(1.0 mm * 9 deg/mm in rad)
    8.93
    """
    return math.atan(rout * math.radians(abs(twist_density_deg_per_mm)))


def legacy_bias_angle(twist_density_deg_per_mm: float, rout: float) -> float:
    """The bias angle that runs recorded before :data:`SAMPLES` existed used when theirs was
    not given: the measured one at the paper's densities and radius, else :func:`bias_angle`.
    Only for reading such records back (:func:`clce_fem.output.checkpoint.case_from_record`).

    Parameters
    ----------
    twist_density_deg_per_mm : float
        Twist density (deg/mm).
    rout : float
        Outer radius (mm).

    Returns
    -------
    float
        ``theta0`` (rad).

    Examples
    --------
    >>> from clce_fem.model.presets import legacy_bias_angle
    >>> round(legacy_bias_angle(18.0, 0.85), 4), round(legacy_bias_angle(12.0, 0.85), 4)
    (0.2575, 0.1762)
    """
    d = abs(twist_density_deg_per_mm)
    for key, angle in BIAS_ANGLE_MEASURED.items():
        if math.isclose(d, key) and math.isclose(rout, GEOMETRY["twisted"]["rout"]):
            return angle
    return bias_angle(d, rout)
