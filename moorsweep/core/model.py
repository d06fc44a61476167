"""Plain physical parameters of one coupled system, independent of any file format.

:class:`SystemParams` is what the numerical core consumes.  It is filled in from a validated
case file by :mod:`moorsweep.app.config` (``Case.to_params()``), but can be built directly in Python
for tests and scripting.  All quantities are SI.  Coordinates are 2-D: ``x`` horizontal, in the
direction of the current; ``y`` vertical, positive up.  The AUV is released at ``release``.

What the compiled (numba) kernels read is :class:`Params`, a NamedTuple of scalars and one array
of per-line properties built by :func:`compile_params` (numba passes NamedTuples by value and caches functions
taking them on disk, unlike jitclasses: numba issues 6522, 9659).  The run state lives apart
from it (:class:`State`, the one state type of the statics, the integrators and the stepper).

Cable properties (:data:`CABLE_FIELDS`) are each either one value shared by every line or an
array with one value per line; the segment count is shared (all lines live in one
``(n_lines, N+1, 2)`` node array).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

# the compiled hydrodynamic models, declared once by name: the kernels branch on these constants
# (compile-time constants for numba), everything else on the names (HYDRO_MODELS)
HM_NONE, HM_MORISON, HM_WAKE2DOF = 0, 1, 2
# compiled-only hydro mode: the body's hydrodynamic force and its velocity Jacobian come from an
# external provider (moorsweep.core.hydro.HydroProvider) through the ``ext`` work array, laid out as
# EXT_F (BODY_DOF) force [N], EXT_J (BODY_DOF^2) row-major dF/dV [N s/m], EXT_V (BODY_DOF) velocity
# the force was evaluated at [m/s], EXT_MA (BODY_DOF^2) row-major added-mass matrix [kg] (the offsets
# are set below BODY_DOF: 0, 2, 6, 8 and N_EXT = 12 for the 2-DOF slice)
HM_EXTERNAL = 3
# synchronisation-type vortex force (Thorsen, Saevik & Larsen 2014, 2016; docs/sync_model.md)
HM_SYNC = 4
HYDRO_MODELS = {"none": HM_NONE, "morison": HM_MORISON, "wake2dof": HM_WAKE2DOF, "sync": HM_SYNC}
# most points of the sync model's excitation-coefficient curve C_v(A/D) (Params.sync_cv_a*, sync_cv_c*)
N_SYNC_CV = 4

# the body's degrees of freedom, declared once: the 2-DOF slice of Hu 2025 translates in x and y
# (no rotation), so its state R, V, A has BODY_DOF entries, its mass matrix and mooring stiffness
# are BODY_DOF x BODY_DOF, and a line's fairlead sits at the centre plus a constant offset
# (Params.line rows LINE_DX, LINE_DY).  The kernels size the body's arrays and the Newton block
# from it (BODY_DOF + N_WAKE_ACC unknowns); a rotating body (3 DOF) needs more than this number
# changed: docs/architecture.md, "A 3-DOF body"
BODY_DOF = 2
# wake-oscillator accelerations solved with the body in the Newton block: (d2q/dt2, d2p/dt2)
N_WAKE_ACC = 2
# the ext work array's layout (see HM_EXTERNAL), sized from the body's degrees of freedom
EXT_F = 0
EXT_J = EXT_F + BODY_DOF
EXT_V = EXT_J + BODY_DOF * BODY_DOF
EXT_MA = EXT_V + BODY_DOF
N_EXT = EXT_MA + BODY_DOF * BODY_DOF

# SystemParams fields that may be given per line (shape (n_lines,)) or shared (a scalar)
CABLE_FIELDS = ("length", "mass_per_length", "cable_diameter", "axial_stiffness", "damping_ratio",
                "cdn", "cdt", "can", "cat")

# slow hydrodynamic memory of a run (state, not parameters), advanced once per accepted step:
# the drag amplification: running mean of y [m], running mean square of its deviation [m^2], current
# amplification factor [-]; the sync model (kernels.sync_phase_update): vortex-force phase phi [rad]
# at time DAF_T [s], its rate d phi/dt there [rad/s], running mean squares of the body's cross-flow
# velocity [m^2/s^2] and acceleration [m^2/s^4], excitation coefficient C_v(A/D) in force [-]
DAF_YM, DAF_MS, DAF_FACTOR, DAF_PHI, DAF_T, DAF_OMEGA, DAF_VMS, DAF_AMS, DAF_CV, N_DAF = range(10)

DRAG_AMPLIFICATION = {"none": 0, "blevins": 1, "vandiver": 2}


class State(NamedTuple):
    """The state of the whole system, the one state type of moorsweep's core: the statics' held
    and equilibrium states, the integrators' run state (changed in place by each step, also in
    compiled code) and :attr:`moorsweep.core.stepper.Stepper.state`.

    ``r, v, a`` (n_lines, N+1, 2): cable node positions [m], velocities [m/s], accelerations
    [m/s^2] (node N is each line's fairlead); ``R, V, A`` (BODY_DOF,): the AUV slice's position
    [m], velocity [m/s], acceleration [m/s^2]; ``wk`` (2 N_WAKE_ACC,): wake (q, dq/dt, p, dp/dt)
    [-, 1/s]; ``wa`` (N_WAKE_ACC,): (d2q/dt2, d2p/dt2) [1/s^2]; ``daf`` (N_DAF,): the slow
    hydrodynamic memory (layout ``DAF_*``).  A state at rest has zero velocities and accelerations.
    """

    r: np.ndarray
    v: np.ndarray
    a: np.ndarray
    R: np.ndarray
    V: np.ndarray
    A: np.ndarray
    wk: np.ndarray
    wa: np.ndarray
    daf: np.ndarray

    def copy(self) -> "State":
        """A deep copy (every array copied; compiled code uses ``integrate.copy_state``)."""
        return State(*(np.array(x, copy=True) for x in self))


def rest_state(r: np.ndarray, R) -> State:
    """A :class:`State` at rest: nodes ``r``, body at ``R``, no wake, the memory empty (factor 1:
    no drag amplification, C_v = 0)."""
    r = np.array(r, dtype=float)
    daf = np.zeros(N_DAF)
    daf[DAF_FACTOR] = 1.0
    return State(r, np.zeros_like(r), np.zeros_like(r), np.array(R, dtype=float), np.zeros(BODY_DOF),
                 np.zeros(BODY_DOF), np.zeros(2 * N_WAKE_ACC), np.zeros(N_WAKE_ACC), daf)

# rows of Params.line (the per-line properties of the compiled kernels): unstretched length
# [m], mass per length [kg/m], diameter [m], EA [N], internal damping BA [N s], normal and
# tangential drag coefficients [-], normal and tangential added-mass coefficients [-], and the
# attachment point of the line's fairlead on the body, (dx, dy) [m] from the body centre
# (SystemParams.attachments; rows of the one per-line array rather than an array of their own:
# every array in Params costs each compiled call a pair of atomic reference counts)
(LINE_LENGTH, LINE_W, LINE_D, LINE_EA, LINE_BA, LINE_CDN, LINE_CDT, LINE_CAN, LINE_CAT, LINE_DX, LINE_DY,
 N_LINE) = range(12)


@dataclass(frozen=True)
class SystemParams:
    """Physical parameters of the moored-AUV system (SI units throughout).

    Every field is required: the case schema (:class:`moorsweep.app.config.Case`) is the one
    source of defaults and of their sources.  Build a default system, with some fields changed,
    by ``moorsweep.app.config.default_params(**overrides)`` (application and verification
    code; the core itself never assumes a default system).

    Parameters
    ----------
    anchors : array (n_lines, 2)
        Anchor positions [m]; each line runs from its anchor to its attachment point on the AUV.
    attachments : array (2,) or (n_lines, 2)
        Attachment point of each line's fairlead on the AUV, (dx, dy) [m] from the body centre
        ``R``: the fairlead node is at ``R + (dx, dy)``.  The 2-DOF slice translates without
        rotating, so the offset is constant.  One (dx, dy) for every line, or one row per line
        in the order of ``anchors`` (assumed: user input; Hu 2025 attaches both cables at the
        AUV centre, (0, 0)).
    release : tuple
        AUV release point [m].
    rho, g : float
        Water density [kg/m^3] and gravity [m/s^2].
    current, current_ramp : float
        Reference current speed U [m/s] in +x and the time [s] over which it ramps up linearly
        (0 = step).
    current_shape : array (n, 2)
        Rows (y [m], factor [-]): the current at height y is ``current * factor``, piecewise
        linear in y between the rows (sorted by y), constant beyond the first and last
        (:func:`current_profile`); ``[[0, 1]]`` is a uniform current.
    current_tide : tuple
        (amplitude [-], period [s], phase [deg]): ``U(t) = U (1 + amplitude sin(2 pi t / period
        + phase))`` on top of the ramp (:func:`current_speed`); amplitude 0 is a steady current.
    seabed_y, seabed_stiffness, seabed_damping : float
        Seabed elevation [m]; contact stiffness [Pa/m] and damping [Pa s/m] per unit of contact
        area d*l (MoorDyn kBot, cBot).
    length, segments, mass_per_length, cable_diameter, axial_stiffness : float or array, int
        Unstretched length [m], segments per line [-] (shared by all lines), mass per length
        [kg/m], diameter [m], EA [N].
    damping_ratio : float or array
        Axial internal damping as the ratio of critical of one segment (MoorDyn BA = -zeta):
        BA = zeta * (L/N) * sqrt(EA w) [N s].
    cdn, cdt, can, cat : float or array
        Normal / tangential drag coefficients (on d and pi d) and added-mass coefficients [-].
        Every cable property (:data:`CABLE_FIELDS`) is one value for all lines or an array of
        shape (n_lines,), one per line in the order of ``anchors``.
    body_mass, body_diameter, body_span, slice_fraction, net_buoyancy : float
        Slice mass [kg], AUV diameter [m], slice span [m], fraction of the cable force the slice
        carries (Hu 2025: 1/7) [-], net buoyancy of the slice [N] (up).
    body_ca : float
        Added-mass coefficient of the AUV section [-] (potential flow: 1).
    hydro_model : str
        ``none`` (no force on the AUV), ``morison`` (drag + added mass), ``wake2dof`` (morison +
        cross-flow and in-line wake oscillators: Facchinetti et al. 2004, Srinil & Zanganeh 2012),
        ``sync`` (morison + a cross-flow vortex force whose phase synchronises with the body's
        cross-flow velocity, Thorsen et al. 2014, 2016; docs/sync_model.md).
    cd, cl0, eps_y, a_y, q0 : float
        Mean drag coefficient; lift amplitude C_L0 (C_L = C_L0 q / 2); cross-flow van der Pol
        epsilon and acceleration coupling A; initial q.
    inline_wake, cd_osc, eps_x, a_x, p0 : bool, float
        In-line oscillator p at twice the shedding frequency: on/off, C_D' (C_D += C_D' p / 2),
        epsilon, coupling, initial p.
    strouhal : float
        Strouhal number St [-]; Omega_f = 2 pi St U / D.
    spring_stiffness, spring_damping_ratio : tuple
        Linear springs (k_x, k_y) [N/m] from the release point to the AUV, with structural
        damping ratios (zeta_x, zeta_y) [-] of the slice mass + added mass: the test rig of the
        VIV validation cases (used with no lines, ``anchors`` of shape (0, 2)).
    fix_x : bool
        Hold x fixed (1-DOF cross-flow rig).
    drag_amplification, daf_window : str, float
        Mean-drag amplification C_D0 -> C_D0 DAF(A*_y): ``none``, ``blevins`` (1 + 2.1 A*) or
        ``vandiver`` (1 + 1.043 (2 A*_rms)^0.65) (Blevins 1990; Vandiver 1983), with A* from a running RMS of
        y over ``daf_window`` Strouhal periods [-].
    shedding_onset_speed : float
        Free-stream speed [m/s] below which no vortices are shed, Re_c nu / D with Re_c = 47 (the
        Hopf bifurcation of the cylinder wake: Provansal, Mathis & Boyer 1987, J. Fluid Mech. 182, 1;
        Williamson 1996, Annu. Rev. Fluid Mech. 28, 477).  The vortex forces of ``wake2dof`` and
        ``sync`` fade in with the Landau amplitude sqrt(Re/Re_c - 1), capped at 1 (full at 2 Re_c):
        in still water they vanish (kernels.shedding_weight).
    sync_f0, sync_df : float
        ``sync`` model: centre f^_0 and half-width Delta f^ of the synchronisation band of the
        non-dimensional vortex-shedding frequency f^ = f D / |U_rel| [-] (Thorsen et al. 2014, 2016;
        MoorDyn v2 ``cF`` = 0.18, ``dF`` = 0.08).
    sync_cv_curve : tuple of (A/D, C_v) pairs
        ``sync`` model: excitation (vortex-force) coefficient C_v as a piecewise-linear function of
        the cross-flow amplitude ratio A/D, held constant beyond its ends; 1 to N_SYNC_CV points
        (one point: a constant, as MoorDyn's ``Cl``).
    sync_phi0 : float
        ``sync`` model: initial phase of the vortex force [rad].
    sync_cv_inline, sync_inline_phase : float
        ``sync`` model, in-line extension (after Ulveseter et al. 2018/2019: an in-line vortex force
        phase-locked at twice the cross-flow phase): C_D += C_v,x cos(2 phi + theta_x) [-], theta_x
        [rad]; C_v,x = 0 switches it off.
    """

    anchors: np.ndarray
    attachments: np.ndarray
    release: tuple[float, float]
    rho: float
    g: float
    current: float
    current_ramp: float
    current_shape: np.ndarray
    current_tide: tuple[float, float, float]
    seabed_y: float
    seabed_stiffness: float
    seabed_damping: float
    length: float | np.ndarray
    segments: int
    mass_per_length: float | np.ndarray
    cable_diameter: float | np.ndarray
    axial_stiffness: float | np.ndarray
    damping_ratio: float | np.ndarray
    cdn: float | np.ndarray
    cdt: float | np.ndarray
    can: float | np.ndarray
    cat: float | np.ndarray
    body_mass: float
    body_diameter: float
    body_span: float
    body_ca: float
    slice_fraction: float
    net_buoyancy: float
    hydro_model: str
    cd: float
    cl0: float
    eps_y: float
    a_y: float
    q0: float
    inline_wake: bool
    cd_osc: float
    eps_x: float
    a_x: float
    p0: float
    strouhal: float
    spring_stiffness: tuple[float, float]
    spring_damping_ratio: tuple[float, float]
    fix_x: bool
    drag_amplification: str
    daf_window: float
    shedding_onset_speed: float
    sync_f0: float
    sync_df: float
    sync_cv_curve: tuple
    sync_phi0: float
    sync_cv_inline: float
    sync_inline_phase: float

    def __post_init__(self):
        shape = np.array(self.current_shape, float).reshape(-1, 2)
        if shape.shape[0] < 1 or np.any(np.diff(shape[:, 0]) <= 0):
            raise ValueError("current_shape: at least one (y, factor) row, y strictly increasing")
        object.__setattr__(self, "current_shape", shape)
        nl = self.n_lines
        att = np.array(self.attachments, float)
        if att.shape != (2,) and att.shape != (nl, 2):
            raise ValueError(f"attachments: shape {att.shape}, expected (2,) or ({nl}, 2) for {nl} lines")
        if not np.all(np.isfinite(att)):
            raise ValueError("attachments: every offset must be finite")
        object.__setattr__(self, "attachments", att)
        for name in CABLE_FIELDS:
            val = getattr(self, name)
            if np.ndim(val) == 0:
                continue
            arr = np.array(val, float).reshape(-1)
            if arr.shape != (nl,):
                raise ValueError(f"{name}: {arr.size} per-line values for {nl} lines")
            object.__setattr__(self, name, arr)

    def line_values(self, name: str) -> np.ndarray:
        """Cable property ``name`` (one of :data:`CABLE_FIELDS`) as an array over the lines (at
        least one entry, so the spring rig's nominal cable still has one)."""
        return np.array(np.broadcast_to(np.asarray(getattr(self, name), float), (max(self.n_lines, 1),)))

    def attachment_offsets(self) -> np.ndarray:
        """Attachment offset (dx, dy) [m] of every line's fairlead from the body centre, shape
        (n_lines, 2) (a shared offset repeated)."""
        return np.array(np.broadcast_to(self.attachments, (self.n_lines, 2)), dtype=np.float64)

    def fairleads(self, body=None) -> np.ndarray:
        """Fairlead points (n_lines, 2) [m] of the lines with the body centre at ``body``
        (default: the release point): ``R + (dx, dy)`` per line."""
        R = np.asarray(self.release if body is None else body, float).reshape(BODY_DOF)
        return R + self.attachment_offsets()

    # ---- derived quantities -------------------------------------------------------------
    @property
    def n_lines(self) -> int:
        """Number of mooring lines [-] (0 for the spring rig)."""
        return int(np.asarray(self.anchors).reshape(-1, 2).shape[0])

    @property
    def body_added_mass(self) -> float:
        """Added mass of the slice, C_a rho pi D^2/4 span [kg]."""
        return self.body_ca * self.rho * np.pi * self.body_diameter**2 / 4.0 * self.body_span

    @property
    def displaced_mass(self) -> float:
        """Mass of water displaced by the slice, rho pi D^2/4 span [kg]."""
        return self.rho * np.pi * self.body_diameter**2 / 4.0 * self.body_span

    @property
    def mass_ratio(self) -> float:
        """m* = slice mass / displaced mass [-]."""
        return self.body_mass / self.displaced_mass

    @property
    def internal_damping(self) -> float | np.ndarray:
        """BA = zeta (L/N) sqrt(EA w) [N s] (MoorDyn, Line.cpp); per line when any input is."""
        return self.damping_ratio * self.length / self.segments * np.sqrt(
            self.axial_stiffness * self.mass_per_length
        )

    @property
    def cable_wet_weight(self) -> float | np.ndarray:
        """Wet weight per unit length of the cable [N/m]; per line when any input is."""
        area = np.pi * self.cable_diameter**2 / 4.0
        return (self.mass_per_length - self.rho * area) * self.g

    def water_speed(self, y: float, t: float | None = None) -> float:
        """The water velocity along +x [m/s] at height ``y`` [m] and time ``t`` [s]
        (:func:`current_speed` times :func:`current_profile`, the functions the compiled kernels
        use); ``t`` None: the steady speed, after the ramp and without the tide."""
        P = compile_params(self)
        ut = self.current if t is None else current_speed(P, t)
        return float(ut * current_profile(P, y))

    @property
    def body_current(self) -> float:
        """The steady current at the release height [m/s]: the speed that sets the AUV's
        shedding frequency, Reynolds number and reduced velocity (``current`` for a uniform
        current)."""
        return float(self.current * np.interp(self.release[1], self.current_shape[:, 0], self.current_shape[:, 1]))

    def shedding_omega(self, u: float | None = None) -> float:
        """Strouhal angular frequency Omega_f = 2 pi St U / D [rad/s] (U: the steady current at
        the release height unless given)."""
        u = self.body_current if u is None else u
        return 2.0 * np.pi * self.strouhal * abs(u) / self.body_diameter

    def axial_omega_max(self) -> float:
        """Highest axial angular frequency of the lines, max over lines of 2 (N/L) sqrt(EA/w) [rad/s].

        From MoorDyn's documentation (troubleshooting: the time step and the axial wave speed): the explicit
        time step must resolve it.
        """
        return float(np.max(self._axial_omegas()))

    def _axial_omegas(self) -> np.ndarray:
        return 2.0 * self.segments / self.line_values("length") * np.sqrt(
            self.line_values("axial_stiffness") / self.line_values("mass_per_length"))

    def explicit_dt_limit(self) -> float:
        """Largest stable RK4 step [s] for the cable's axial modes.

        The top axial mode has eigenvalues -omega (zeta +- sqrt(zeta^2 - 1)); for zeta <= 1 their
        modulus is omega, above it the fast one grows to omega (zeta + sqrt(zeta^2 - 1)).  RK4's
        stability region reaches 2.785 on the real axis and at least 2.6 in every direction of
        the left half-plane, so dt <= 2.6 / |lambda|max (the same argument as MoorDyn's
        RK2 time-step limit); seabed contact adds omega = sqrt(kBot d l / m_node).
        """
        l0 = self.line_values("length") / self.segments
        m_node = self.line_values("mass_per_length") * l0
        w_bed = np.sqrt(self.seabed_stiffness * self.line_values("cable_diameter") * l0 / m_node)
        z = self.line_values("damping_ratio")
        lam = self._axial_omegas() * np.maximum(1.0, z + np.sqrt(np.maximum(z * z - 1.0, 0.0)))
        return float(np.min(2.6 / np.maximum(lam, w_bed)))


class Params(NamedTuple):
    """Parameters as the compiled kernels read them (SI; meanings and sources in
    :class:`SystemParams`).  Built by :func:`compile_params`; never changed during a run."""

    rho: float  # water density [kg/m^3]
    g: float  # gravity [m/s^2]
    current: float  # reference current U [m/s]
    current_ramp: float  # linear ramp time of the current [s]
    shape: np.ndarray  # (2, n): heights y [m] (row 0) and factors [-] (row 1) of the current profile
    tide_amp: float  # tidal amplitude, a fraction of U [-]
    tide_omega: float  # tidal angular frequency 2 pi / period [rad/s]
    tide_phase: float  # tidal phase [rad]
    seabed_y: float  # seabed elevation [m]
    seabed_k: float  # contact stiffness kBot [Pa/m]
    seabed_c: float  # contact damping cBot [Pa s/m]
    body_mass: float  # slice mass [kg]
    body_added_mass: float  # built-in added mass C_a rho pi D^2/4 span [kg]
    body_d: float  # AUV diameter [m]
    span: float  # slice span [m]
    frac: float  # slice fraction of the cable forces [-]
    net_buoyancy: float  # [N]
    hydro_model: int  # HYDRO_MODELS value, or HM_EXTERNAL
    cd: float  # mean drag coefficient C_D0 [-]
    cl0: float  # lift amplitude C_L0 (0 without wake) [-]
    eps_y: float  # cross-flow van der Pol epsilon [-]
    a_y: float  # cross-flow coupling A_y [-]
    inline: int  # 1: in-line oscillator on
    cd_osc: float  # fluctuating drag C_D' [-]
    eps_x: float  # in-line epsilon [-]
    a_x: float  # in-line coupling A_x [-]
    strouhal: float  # St [-]
    release_x: float  # spring rig anchor point x [m]
    release_y: float  # spring rig anchor point y [m]
    kx: float  # spring stiffness [N/m]
    ky: float
    cx: float  # spring damping [N s/m]
    cy: float
    fix_x: int  # 1: hold x (1-DOF rig)
    daf_kind: int  # DRAG_AMPLIFICATION value
    daf_tau: float  # time constant of the running amplitude [s]
    u_onset: float  # free-stream speed of the onset of vortex shedding [m/s] (SystemParams.shedding_onset_speed)
    sync_f0: float  # centre of the synchronisation band f^_0 [-]
    sync_df: float  # half-width of the band Delta f^ [-]
    sync_cv_n: int  # points of the C_v(A/D) curve (1..N_SYNC_CV)
    sync_cv_a0: float  # the curve's A/D [-] ...
    sync_cv_a1: float
    sync_cv_a2: float
    sync_cv_a3: float
    sync_cv_c0: float  # ... and C_v [-] (scalars: an extra array would cost reference counts per call)
    sync_cv_c1: float
    sync_cv_c2: float
    sync_cv_c3: float
    sync_cvx: float  # in-line vortex-force coefficient C_v,x [-] (0: off)
    sync_thx: float  # its phase offset theta_x against 2 phi [rad]
    # per line, shape (N_LINE, n_lines): row LINE_* of line l is its cable property or its
    # attachment offset (one array, not eleven: every compiled call that cannot prune its
    # reference counts pays one atomic increment and decrement per array in a NamedTuple argument)
    line: np.ndarray


def compile_params(p: SystemParams, external: bool = False) -> Params:
    """The :class:`Params` of ``p`` for the compiled kernels.

    ``external``: the body's hydrodynamics come from an external provider (hydro model
    ``HM_EXTERNAL``; no wake oscillators, the provider's added mass replaces ``body_ca``).
    Every field has a fixed type (float, int, float64 array) so numba compiles one signature.
    """
    nl = p.n_lines
    wake = p.hydro_model == "wake2dof" and not external
    cv = [(float(a), float(c)) for a, c in p.sync_cv_curve]
    if not 1 <= len(cv) <= N_SYNC_CV or any(b[0] <= a[0] for a, b in zip(cv, cv[1:])):
        raise ValueError(f"sync_cv_curve: 1 to {N_SYNC_CV} points with increasing A/D, got {p.sync_cv_curve!r}")
    cv_pad = cv + [cv[-1]] * (N_SYNC_CV - len(cv))
    mtot = p.body_mass + p.body_added_mass
    kx, ky = (float(k) for k in p.spring_stiffness)
    om = p.shedding_omega()
    off = p.attachment_offsets()

    def per_line(x):
        # a writable copy: ascontiguousarray keeps a 0- or 1-element broadcast view (read-only), and
        # numba compiles every kernel again for Params with readonly arrays (spring rig, one line)
        return np.array(np.broadcast_to(np.asarray(x, float), (max(nl, 1),))[:nl], dtype=np.float64)

    return Params(
        rho=float(p.rho), g=float(p.g), current=float(p.current), current_ramp=float(p.current_ramp),
        shape=np.array(p.current_shape.T, dtype=np.float64), tide_amp=float(p.current_tide[0]),
        tide_omega=float(2.0 * np.pi / p.current_tide[1]), tide_phase=float(np.radians(p.current_tide[2])),
        seabed_y=float(p.seabed_y), seabed_k=float(p.seabed_stiffness), seabed_c=float(p.seabed_damping),
        body_mass=float(p.body_mass), body_added_mass=float(p.body_added_mass), body_d=float(p.body_diameter),
        span=float(p.body_span), frac=float(p.slice_fraction), net_buoyancy=float(p.net_buoyancy),
        hydro_model=int(HM_EXTERNAL if external else HYDRO_MODELS[p.hydro_model]),
        cd=float(p.cd), cl0=float(p.cl0) if wake else 0.0, eps_y=float(p.eps_y), a_y=float(p.a_y),
        inline=int(bool(p.inline_wake and wake)), cd_osc=float(p.cd_osc), eps_x=float(p.eps_x), a_x=float(p.a_x),
        strouhal=float(p.strouhal), release_x=float(p.release[0]), release_y=float(p.release[1]),
        kx=kx, ky=ky,
        cx=float(2.0 * p.spring_damping_ratio[0] * np.sqrt(max(kx, 0.0) * mtot)),
        cy=float(2.0 * p.spring_damping_ratio[1] * np.sqrt(max(ky, 0.0) * mtot)),
        fix_x=int(bool(p.fix_x)), daf_kind=int(DRAG_AMPLIFICATION[p.drag_amplification]),
        daf_tau=float(p.daf_window * 2.0 * np.pi / om if om > 0 else 1.0),
        u_onset=float(p.shedding_onset_speed), sync_f0=float(p.sync_f0), sync_df=float(p.sync_df),
        sync_cv_n=int(len(cv)), sync_cv_a0=cv_pad[0][0], sync_cv_a1=cv_pad[1][0], sync_cv_a2=cv_pad[2][0],
        sync_cv_a3=cv_pad[3][0], sync_cv_c0=cv_pad[0][1], sync_cv_c1=cv_pad[1][1], sync_cv_c2=cv_pad[2][1],
        sync_cv_c3=cv_pad[3][1], sync_cvx=float(p.sync_cv_inline), sync_thx=float(p.sync_inline_phase),
        line=np.array([per_line(x) for x in (p.length, p.mass_per_length, p.cable_diameter, p.axial_stiffness,
                                             p.internal_damping, p.cdn, p.cdt, p.can, p.cat)]
                      + [off[:, 0], off[:, 1]], dtype=np.float64).reshape(N_LINE, nl),
    )


# ---- the water: one definition, compiled by moorsweep.core.kernels and called as it is from Python


def current_speed(P: Params, t: float) -> float:
    """The current's reference speed [m/s] at time t [s]: ``U`` ramped linearly over
    ``current_ramp`` seconds, times ``1 + tide_amp sin(tide_omega t + tide_phase)``.

    Plain Python on a :class:`Params`: ``moorsweep.core.kernels.current_at`` is this function
    compiled, so the compiled dynamics, the statics and the Python-side providers (the CFD
    inflow, :class:`moorsweep.core.hydro.MorisonProvider`) share one definition.  A steady
    current (``tide_amp == 0``) skips the tide, so its values are those of the uniform-current
    code before the tide existed, bit for bit.  Every field is read before the first branch (the
    reference counts: see :func:`current_profile`)."""
    u = P.current
    ramp = P.current_ramp
    amp = P.tide_amp
    omega = P.tide_omega
    phase = P.tide_phase
    if ramp > 0.0 and t < ramp:
        u = u * max(t, 0.0) / ramp
    if amp != 0.0:
        u = u * (1.0 + amp * np.sin(omega * t + phase))
    return u


def current_profile(P: Params, y: float) -> float:
    """Factor [-] of the current at height ``y`` [m]: piecewise linear through ``P.shape``,
    constant beyond its first and last rows (a one-row shape is uniform and costs no
    interpolation).

    Written as a loop over scalars, as np.interp computes it (``slope (y - y_j) + f_j``), not as
    ``np.interp(y, P.shape[0], P.shape[1])``, and with ``P`` read once before any branch and no
    early exit: row views, an early return or a field of ``P`` first read inside a branch make
    numba keep the reference counts of every array of ``P`` in ``line_forces``, which calls this
    for each node (moorsweep.core.integrate's note on counts).  A height on a point y_j gives
    f_j exactly."""
    s = P.shape
    n = s.shape[1]
    f = s[1, 0]
    for j in range(1, n):
        if y >= s[0, j]:
            f = s[1, j]
        elif y > s[0, j - 1]:
            f = (s[1, j] - s[1, j - 1]) / (s[0, j] - s[0, j - 1]) * (y - s[0, j - 1]) + s[1, j - 1]
    return f


def water_velocity(P: Params, x: float, y: float, t: float) -> float:
    """Water velocity along +x [m/s] at (x, y) [m] and time t [s] (2-D: the current has no
    vertical part; x enters nothing yet, it is in the signature so a current varying along the
    flow needs no change of the callers)."""
    return current_speed(P, t) * current_profile(P, y)


def initial_daf(p: SystemParams) -> np.ndarray:
    """Slow hydrodynamic memory at the start of a run (layout ``DAF_*``): mean y at the release
    point, no fluctuation yet, factor 1; for ``sync`` the phase ``sync_phi0`` at t = 0 turning at
    2 pi f^_0 |U(0)|/D (body at rest) and the excitation coefficient of A/D = 0."""
    d = np.zeros(N_DAF)
    d[DAF_YM] = p.release[1]
    d[DAF_MS] = 0.0
    d[DAF_FACTOR] = 1.0
    if p.hydro_model == "sync":
        u0 = abs(p.current) if p.current_ramp <= 0.0 else 0.0
        d[DAF_PHI] = p.sync_phi0
        d[DAF_T] = 0.0
        d[DAF_OMEGA] = 2.0 * np.pi * p.sync_f0 * u0 / p.body_diameter
        d[DAF_CV] = float(p.sync_cv_curve[0][1])
    return d


# ---- numerical settings (no compiled code here, so the schema can import them) ----------------

INTEGRATORS = ("implicit", "explicit")
INITIAL_STATES = ("held", "equilibrium")


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of one run.

    Parameters
    ----------
    duration : float
        Simulated time [s] (Hu 2025: 700 s).
    integrator : str
        ``implicit`` (generalised-alpha, default) or ``explicit`` (RK4 reference).
    dt : float or None
        Time step [s]; None picks ``dt_implicit`` capped at T_St/200 for ``implicit`` and
        0.5 x the RK4 stability limit for ``explicit``.
    output_dt, snapshot_dt : float
        Sampling interval of the time series and of the cable snapshots [s].
    initial : str
        ``held``: AUV held at the release point with the cables in static equilibrium, then
        released (Hu 2025); ``equilibrium``: start at rest at the static equilibrium of the
        whole system.
    rho_inf : float
        Spectral radius at infinite frequency of the generalised-alpha scheme [-]; < 1 damps
        the unresolved axial modes (assumed 0.6).
    newton_tol : float
        Newton convergence: position correction below this [m].
    strain_limit : float
        Strain beyond which the run is declared diverged [-].
    coupling_tol, max_coupling : float, int
        Strong coupling to an external hydro provider (:mod:`moorsweep.core.stepper`): a step
        is accepted when the body's alpha-level state changes by less than ``coupling_tol``
        between iterations, measured as a displacement max(|d x|, dt |d v|, dt^2 |d a|) [m]
        (assumed 1e-10 m: 1/10 of the Newton tolerance); at most ``max_coupling`` iterations.
    coupling_relaxation, coupling_omega : str, float
        ``none`` (plain fixed point, relaxation factor ``coupling_omega``) or ``aitken``
        (Aitken's dynamic relaxation, Kuettler & Wall 2008, starting from ``coupling_omega``).
    """

    duration: float = 700.0
    integrator: str = "implicit"
    dt: float | None = None
    output_dt: float = 0.25
    snapshot_dt: float = 10.0
    initial: str = "held"
    rho_inf: float = 0.6
    newton_tol: float = 1e-9
    max_newton: int = 12
    strain_limit: float = 0.5
    dt_implicit: float = 0.05
    shedding_steps: float = 200.0
    coupling_tol: float = 1e-10
    max_coupling: int = 30
    coupling_relaxation: str = "none"
    coupling_omega: float = 1.0


def choose_dt(p: SystemParams, s: SolverSettings) -> float:
    """The time step [s] a run will use (see :class:`SolverSettings`)."""
    if s.dt is not None:
        return float(s.dt)
    if s.integrator == "explicit":
        return 0.5 * p.explicit_dt_limit()
    om = p.shedding_omega()
    dt = s.dt_implicit
    if om > 0:
        dt = min(dt, 2.0 * np.pi / om / s.shedding_steps)
    return dt
