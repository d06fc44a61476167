"""Case files: a strict pydantic (v2) schema, one-line error reports, conversion to physics.

Every field carries its SI unit and its source in ``json_schema_extra`` and its description.
Key paths such as ``current.velocity`` or ``cable.length`` are a public contract (sweeps and
``--set`` use them).  The paper-matching default mooring geometry lives in one place,
:data:`DEFAULT_ANCHORS` / :data:`DEFAULT_SEABED_Y`.
"""

from __future__ import annotations

import difflib
import math
import re
import types
import typing
import warnings
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel, ConfigDict, Field, ValidationError, create_model, field_validator, model_serializer, model_validator,
)

from moorsweep.app.limits import LimitError, LimitsMixin
from moorsweep.app.limits import load as _load_limited
from moorsweep.app.limits import read_limited
from moorsweep.errors import ConfigError
from moorsweep.core.model import SystemParams
from moorsweep.core.model import SolverSettings

SCHEMA_VERSION = 1

# Default geometry: NOT given by Hu 2025.  Chosen by the geometry study
# (`python -m moorsweep.studies.paper_study`, docs/paper_study.md): anchors on a flat seabed 6 m below
# the release point and 10 m up- and downstream scored best against the paper's qualitative
# findings (2 of 8 for every geometry tried; ties broken by the amplitude distance).  A 12 m line
# is then 0.34 m longer than the anchor-release distance (11.66 m) and starts slack, as the
# paper describes.  Only a/L matters while no line touches the seabed: the depth shifts the
# whole picture vertically.  Change it here only.
DEFAULT_ANCHORS = ((-10.0, -6.0), (10.0, -6.0))
DEFAULT_SEABED_Y = -6.0
# Coefficient sets are package data (moorsweep/app/data/*.json, with their sources):
# coefficient_sets.json holds literature, calibrated and cfd2d; sync_cfd24.json the sync model's
# set written by `python -m moorsweep.studies.fit_sync` (docs/sync_cfd24.md; tests/test_fit_sync.py)
DATA_DIR = Path(__file__).resolve().parent / "data"
SYNC_CFD24_PATH = DATA_DIR / "sync_cfd24.json"


def _load_set(path: Path, name: str | None = None) -> dict:
    """A stored coefficient set (package data) without its ``_about``/``_source`` records."""
    import json

    d = json.loads(path.read_text())
    if name is not None:
        d = d[name]
    return {k: v for k, v in d.items() if not k.startswith("_")}


# `python -m moorsweep.studies.fit_cfd2d` prints this set (docs/cfd2d.md); tests/test_cfd2d.py checks it
CFD2D_SET = _load_set(DATA_DIR / "coefficient_sets.json", "cfd2d")
MAX_STRAIN_REACH = 0.02  # anchors farther than L (1 + this) cannot be reached (steel wire ~1-2 %)


def _f(default, unit: str, source: str, description: str, **kw):
    return Field(default, description=description, json_schema_extra={"unit": unit, "source": source}, **kw)


def _strict_value(ann, v):
    """``v`` checked against the annotation ``ann`` without pydantic's lax coercions.

    pydantic (lax mode) takes ``true`` as 1.0, ``"12"`` as 12.0 and ``1``/``"yes"`` as True; a
    case file means none of these.  Numbers stay numbers (an int for a float, an integral float
    for an int), ``-0.0`` becomes ``0.0`` (the same case, the same job id).  Raises ValueError.
    """
    origin = typing.get_origin(ann)
    if origin is typing.Annotated:
        return _strict_value(typing.get_args(ann)[0], v)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(ann) if a is not type(None)]
        if v is None and len(args) < len(typing.get_args(ann)):
            return v
        first = None
        for a in args:
            try:
                return _strict_value(a, v)
            except ValueError as exc:
                first = first or exc
        raise first
    if origin in (tuple, list) and isinstance(v, (list, tuple)):
        args = typing.get_args(ann)
        if origin is list and args:
            return [_strict_value(args[0], x) for x in v]
        if origin is tuple and len(args) == len(v):
            out = []
            for i, (a, x) in enumerate(zip(args, v)):
                try:
                    out.append(_strict_value(a, x))
                except ValueError as exc:
                    raise ValueError(f"item {i}: {exc}") from None
            return out
        return v
    if ann in (float, int):
        if isinstance(v, bool):
            raise ValueError(f"must be a number, not a boolean ({str(v).lower()})")
        if isinstance(v, str):
            import re

            m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z%°µ].*)", v)
            if m:  # a number with a unit (issue 20): values are plain SI numbers, the unit is the schema's
                raise ValueError(f"must be a plain number in SI units, without a unit ({v!r}: write "
                                 f"{m.group(1)}; `moorsweep schema` gives each key's unit)")
            raise ValueError(f"must be a number, not a string ({v!r}: write it without quotes)")
        if isinstance(v, float) and v == 0.0:
            return 0.0  # -0.0 and 0.0: one case
        return v
    if ann is bool and not isinstance(v, bool):
        raise ValueError(f"must be true or false (got {v!r})")
    return v


class Strict(BaseModel):
    """Base model: unknown keys are errors, assignment is validated, types are strict
    (no booleans or strings as numbers, no numbers as booleans; see :func:`_strict_value`)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    @field_validator("*", mode="before")
    @classmethod
    def _strict_types(cls, v, info):
        field = cls.model_fields.get(info.field_name)
        return v if field is None else _strict_value(field.annotation, v)


class Environment(Strict):
    """Water and gravity."""

    rho: float = _f(1025.0, "kg/m^3", "assumed: sea water", "Water density.", gt=0, allow_inf_nan=False)
    g: float = _f(9.81, "m/s^2", "standard gravity", "Gravitational acceleration.", gt=0, allow_inf_nan=False)


class Tide(Strict):
    """A tidal modulation of the current: ``U(t) = U (1 + amplitude sin(2 pi t / period + phase))``."""

    amplitude: float = _f(0.0, "-", "assumed: user input (a fraction of current.velocity)",
                          "Tidal amplitude as a fraction of current.velocity; |amplitude| < 1 keeps the current "
                          "flowing along +x.", gt=-1.0, lt=1.0, allow_inf_nan=False)
    period: float = _f(44712.0, "s", "M2 lunar semidiurnal tide, 12.42 h (Pugh 1987, Tides, Surges and Mean Sea-Level)",
                       "Tidal period.", gt=0, allow_inf_nan=False)
    phase: float = _f(0.0, "deg", "assumed: user input", "Tidal phase at t = 0.", ge=-360.0, le=360.0,
                      allow_inf_nan=False)


class Current(Strict):
    """The current along +x: a reference speed, optionally shaped with height and modulated by a
    tide, ramped up from 0 over ``ramp_time`` (moorsweep.core.model.water_velocity)."""

    velocity: float = _f(0.0809, "m/s", "Hu 2025 section 4.1 (0.0486, 0.0648, 0.0809)",
                         "Reference current velocity along +x (the speed where current.shape's factor is 1; "
                         "the uniform speed without a shape).", ge=0, le=5.0, allow_inf_nan=False)
    ramp_time: float = _f(0.0, "s", "assumed: Hu 2025 releases into a steady current (step)",
                          "Time over which the current ramps up linearly from 0.", ge=0, allow_inf_nan=False)
    shape: list[tuple[float, float]] | None = _f(
        None, "m, -", "assumed: user input (Hu 2025 has a uniform current)",
        "Current profile [[y, factor], ...]: the speed at height y (m, the anchors' frame) is current.velocity x "
        "factor, piecewise linear in y, constant beyond the first and last point; y strictly increasing. "
        "Omitted: uniform.", min_length=1, max_length=200)
    tide: Tide | None = _f(None, "-", "assumed: user input (Hu 2025 has a steady current)",
                           "Tidal modulation {amplitude, period, phase} on top of the ramp. Omitted: steady.")

    @model_validator(mode="after")
    def _shape_sorted(self):
        if self.shape is not None:
            ys = [y for y, _ in self.shape]
            if any(not math.isfinite(v) for row in self.shape for v in row):
                raise ValueError("current.shape: every y and factor must be finite")
            if any(b <= a for a, b in zip(ys, ys[1:])):
                raise ValueError("current.shape: the heights y must be strictly increasing")
            if any(f < 0 for _, f in self.shape):
                raise ValueError("current.shape: a factor must be >= 0 (the current flows along +x)")
        return self

    @model_serializer(mode="wrap")
    def _drop_unset(self, handler):
        # an omitted shape or tide is the uniform, steady current of before these keys: left out
        # of the serialised case, so the job ids of such cases are those they always had
        data = handler(self)
        if isinstance(data, dict):
            for key in ("shape", "tide"):
                if data.get(key, 0) is None:
                    data.pop(key)
        return data

    def shape_array(self) -> list[list[float]]:
        """The profile rows (y [m], factor [-]); ``[[0, 1]]`` when uniform."""
        return [[0.0, 1.0]] if self.shape is None else [list(map(float, r)) for r in self.shape]

    def tide_tuple(self) -> tuple[float, float, float]:
        """(amplitude [-], period [s], phase [deg]); amplitude 0 when steady."""
        t = self.tide or Tide()
        return (t.amplitude, t.period, t.phase)


class Seabed(Strict):
    """Flat seabed with spring-damper contact (MoorDyn kBot, cBot)."""

    y: float = _f(DEFAULT_SEABED_Y, "m", "assumed: not in Hu 2025 (see DEFAULT_ANCHORS)",
                  "Seabed elevation.", allow_inf_nan=False)
    stiffness: float = _f(3.0e6, "Pa/m", "MoorDyn default kBot", "Contact stiffness per unit contact area d*l.",
                          gt=0, allow_inf_nan=False)
    damping: float = _f(3.0e5, "Pa s/m", "MoorDyn default cBot", "Contact damping per unit contact area.",
                        ge=0, allow_inf_nan=False)


class Springs(Strict):
    """Linear spring rig replacing the cables (the VIV validation cases V0-V4 of docs/validation.md)."""

    stiffness: tuple[float, float] = _f((10.0, 10.0), "N/m", "assumed: test rig",
                                        "Spring stiffness (k_x, k_y) from the release point.")
    damping_ratio: tuple[float, float] = _f((0.0, 0.0), "-", "assumed: test rig",
                                            "Structural damping ratios (zeta_x, zeta_y) of mass + added mass.")
    fix_x: bool = _f(False, "-", "assumed: 1-DOF rig", "Hold x fixed (cross-flow-only rig).")


class Cable(Strict):
    """Cable properties shared by every mooring line, unless a ``mooring.lines`` item overrides them
    (Hu 2025 Table 1)."""

    length: float = _f(12.0, "m", "Hu 2025 Table 1", "Unstretched length of every mooring line.",
                       gt=0, le=1000.0, allow_inf_nan=False)
    segments: int = _f(20, "-", "assumed: convergence study (validation case 4)", "Segments per line.",
                       ge=1, le=500)
    mass_per_length: float = _f(1.56, "kg/m", "Hu 2025 Table 1", "Linear density.", gt=0, allow_inf_nan=False)
    diameter: float = _f(0.02, "m", "Hu 2025 Table 1", "Cable diameter (drag, buoyancy, added mass).",
                         gt=0, le=1.0, allow_inf_nan=False)
    axial_stiffness: float = _f(1.0e7, "N", "assumed: 20 mm steel wire rope, EA ~ 1e7 N (not in Hu 2025)",
                                "Axial stiffness EA.", gt=0, allow_inf_nan=False)
    damping_ratio: float = _f(1.0, "-", "assumed: MoorDyn BA = -1 (critical segment damping)",
                              "Internal axial damping as a fraction of critical per segment.", ge=0,
                              allow_inf_nan=False)
    cdn: float = _f(1.2, "-", "assumed: circular cylinder, MoorDyn example value",
                    "Normal drag coefficient (on d).", ge=0, allow_inf_nan=False)
    cdt: float = _f(0.008, "-", "assumed: MoorDyn example value for wire",
                    "Tangential drag coefficient (on pi d).", ge=0, allow_inf_nan=False)
    can: float = _f(1.0, "-", "Hu 2025 section 2.2.2 (k_alpha = 1)", "Transverse added-mass coefficient.",
                    ge=0, allow_inf_nan=False)
    cat: float = _f(0.0, "-", "Hu 2025 section 2.2.2 (tangential added mass neglected)",
                    "Tangential added-mass coefficient.", ge=0, allow_inf_nan=False)


def _line_fields() -> dict:
    """Every :class:`Cable` key as an optional per-line override (same unit, source and bounds
    as the shared key; ``None`` = take the ``cable`` section's value).  ``segments`` may only
    repeat ``cable.segments`` (checked in :class:`Case`)."""
    from typing import Annotated, Optional

    out = {}
    for name, f in Cable.model_fields.items():
        ann = Annotated[(f.annotation, *f.metadata)] if f.metadata else f.annotation
        extra = dict(f.json_schema_extra or {})
        extra["source"] = "overrides cable." + name + " for this line (" + extra.get("source", "") + ")"
        out[name] = (Optional[ann], Field(None, description=f"This line's cable.{name} (null: the shared value). "
                                          f"{f.description}", json_schema_extra=extra))
    return out


class _LineBase(Strict):
    """One mooring line: its anchor and any :class:`Cable` key that differs from the shared
    ``cable`` section.  ``segments`` must equal ``cable.segments`` (the compiled core keeps every
    line in one (n_lines, N+1, 2) node array)."""

    anchor: tuple[float, float] = _f(..., "m", "assumed: not in Hu 2025", "Anchor position [x, y]; the line runs "
                                     "from it to its attachment point on the AUV.")
    attachment: tuple[float, float] = _f(
        (0.0, 0.0), "m", "assumed: user input; Hu 2025 attaches both cables at the AUV centre",
        "Attachment point of this line's fairlead on the AUV, [dx, dy] from the AUV centre (the slice translates "
        "without rotating, so the offset is constant). Default [0, 0]: the centre.")

    @model_serializer(mode="wrap")
    def _drop_centre_attachment(self, handler):
        # the default attachment (the AUV centre) is left out of the serialised case, so the job
        # ids of cases written before the key existed are those they always had
        data = handler(self)
        if isinstance(data, dict) and tuple(data.get("attachment", ())) == (0.0, 0.0):
            data.pop("attachment")
        return data


Line = create_model("Line", __base__=_LineBase, __doc__=_LineBase.__doc__, **_line_fields())


class Mooring(Strict):
    """The lines: one per anchor, each ending at the AUV centre (or, in ``lines``, at its own
    ``attachment`` offset from it).

    Two forms: ``anchors`` (short form: every line is the shared ``cable``) or ``lines`` (each
    item an ``anchor`` and any ``cable.*`` key of its own, overriding the shared section).
    ``lines`` is left out of the case's serialised form when not given, so the job ids of
    short-form cases are those they had before ``lines`` existed.
    """

    model: Literal["cables", "springs"] = _f("cables", "-", "Hu 2025 (cables)",
                                             "cables: lumped-mass lines; springs: linear spring rig.")
    springs: Springs = Field(default_factory=Springs)

    anchors: list[tuple[float, float]] = _f(
        [tuple(a) for a in DEFAULT_ANCHORS], "m",
        "assumed: not in Hu 2025 (two-point mooring, section 2.1)",
        "Anchor positions [[x, y], ...]; each line runs from an anchor to the AUV centre.",
        min_length=1, max_length=8)


    lines: list[Line] | None = _f(
        None, "-", "moorsweep (issue 9)",
        "Lines of their own: [{anchor: [x, y], length: ..., <any cable.* key>}, ...]; each item overrides the "
        "shared cable section; replaces mooring.anchors.", min_length=1, max_length=8)

    @model_validator(mode="after")
    def _one_form(self):
        if self.lines is not None and "anchors" in self.model_fields_set:
            raise ValueError("give either mooring.anchors or mooring.lines, not both")
        return self

    @model_serializer(mode="wrap")
    def _drop_unset_lines(self, handler):
        data = handler(self)
        if isinstance(data, dict):
            if data.get("lines", 0) is None:
                data.pop("lines")
            elif "lines" in data:
                data.pop("anchors", None)  # the anchors are the lines' own
        return data

    def anchor_list(self) -> list[tuple[float, float]]:
        """Anchor of every line, in order."""
        return [tuple(ln.anchor) for ln in self.lines] if self.lines is not None else list(self.anchors)

    def attachment_list(self) -> list[tuple[float, float]]:
        """Attachment offset (dx, dy) [m] of every line's fairlead from the AUV centre, in order."""
        if self.lines is None:
            return [(0.0, 0.0)] * len(self.anchors)
        return [tuple(map(float, ln.attachment)) for ln in self.lines]

    def has_offsets(self) -> bool:
        """True when some line is attached away from the AUV centre."""
        return any(a != (0.0, 0.0) for a in self.attachment_list())


class Auv(Strict):
    """The AUV and the 2-D slice that is simulated."""

    diameter: float = _f(0.534, "m", "Hu 2025 Table 1", "AUV diameter D.", gt=0, allow_inf_nan=False)
    mass: float = _f(1438.0, "kg", "Hu 2025 Table 1", "Mass of the whole AUV.", gt=0, allow_inf_nan=False)
    length: float = _f(7.0, "m", "Hu 2025 Table 1", "Length of the whole AUV.", gt=0, allow_inf_nan=False)
    slice_span: float = _f(1.0, "m", "Hu 2025 section 2.1 (1 m Fluent slice)",
                           "Span of the simulated slice; the slice carries slice_span/length of the mass "
                           "and of the cable force ((F1 + F2)/7).", gt=0, allow_inf_nan=False)
    buoyancy: Literal["given", "displaced"] = _f(
        "given", "-", "Hu 2025 section 2.1 gives 49 N",
        "'given': use net_buoyancy; 'displaced': rho g V - m g of the slice, V its circumscribing cylinder "
        "(236.7 N for Hu's data).")
    net_buoyancy: float = _f(49.0, "N", "Hu 2025 section 2.1", "Net buoyancy of the slice (up).",
                             allow_inf_nan=False)
    added_mass_coeff: float = _f(1.0, "-", "potential flow (Facchinetti 2004 C_M = 1)",
                                 "Added-mass coefficient of the section.", ge=0, allow_inf_nan=False)
    release: tuple[float, float] = _f((0.0, 0.0), "m", "Hu 2025 Table 1 (centre of gravity (0, 0))",
                                      "Release point of the AUV centre.")


class CrossFlowWake(Strict):
    """Cross-flow van der Pol wake oscillator q (lift)."""

    cl0: float = _f(0.3, "-", "hydro.coefficients (calibrated 0.6; literature 0.3, Facchinetti et al. 2004; "
                    "cfd2d: fitted to the 2-D CFD, docs/cfd2d.md)",
                    "Fixed-cylinder lift amplitude C_L0 (C_L = C_L0 q/2).",
                    ge=0, allow_inf_nan=False)
    eps: float = _f(0.3, "-", "hydro.coefficients (calibrated 0.8; literature 0.3, Facchinetti et al. 2004; "
                    "cfd2d: fitted to the 2-D CFD's forced cross-flow map, docs/cfd2d.md)",
                    "van der Pol parameter epsilon.", gt=0, allow_inf_nan=False)
    coupling: float = _f(12.0, "-", "hydro.coefficients (calibrated, literature: 12, Facchinetti et al. 2004; "
                         "cfd2d: fitted to the 2-D CFD's forced cross-flow map, docs/cfd2d.md)",
                         "Acceleration coupling A.", ge=0, allow_inf_nan=False)
    q0: float = _f(0.1, "-", "assumed: a small start of the wake (Facchinetti et al. 2004 start near rest)", "Initial q.", allow_inf_nan=False)


class InLineWake(Strict):
    """In-line wake oscillator p at twice the shedding frequency (fluctuating drag)."""

    enabled: bool = _f(True, "-", "Srinil & Zanganeh 2012 (in-line oscillator at twice the shedding frequency)", "Include the in-line oscillator.")
    cd_osc: float = _f(0.2, "-", "Srinil & Zanganeh 2012, Ocean Eng. 53",
                       "Fluctuating drag amplitude C_D' (C_D += C_D' p/2).", ge=0, allow_inf_nan=False)
    eps: float = _f(0.3, "-", "Facchinetti et al. 2004 (the cross-flow value, used in-line too)", "van der Pol parameter epsilon.", gt=0, allow_inf_nan=False)
    coupling: float = _f(12.0, "-", "Facchinetti et al. 2004 (acceleration coupling A)", "Acceleration coupling A.", ge=0, allow_inf_nan=False)
    p0: float = _f(0.1, "-", "assumed: a small start of the wake", "Initial p.", allow_inf_nan=False)


class Sync(Strict):
    """Synchronisation-type cross-flow vortex force (``hydro.model: sync``; docs/sync_model.md).

    Thorsen, Saevik & Larsen (J. Fluids Struct. 2014 and 2016): a
    lift ``1/2 rho D s |U_rel| C_v cos(phi) (e_z x U_rel)`` whose phase obeys
    ``dphi/dt = 2 pi (|U_rel|/D) [f0 + df sin(phi_y' - phi)]``, phi_y' the phase of the body's
    cross-flow velocity.  Defaults: MoorDyn v2's published set (docs/inputs.rst, source/Line.cpp).
    """

    f0: float = _f(0.18, "-", "MoorDyn v2 docs/inputs.rst: cF default 0.18 (Thorsen et al. 2016 theory)",
                   "Centre of the synchronisation band of the non-dimensional frequency f D/|U_rel|.",
                   gt=0, allow_inf_nan=False)
    df: float = _f(0.08, "-", "MoorDyn v2 docs/inputs.rst: dF default 0.08 (Thorsen et al. 2016 theory)",
                   "Half-width of the synchronisation band (f0 +- df).", ge=0, allow_inf_nan=False)
    cv_curve: list[tuple[float, float]] = _f(
        [(0.0, 0.8)], "[-, -]", "MoorDyn v2 docs/inputs.rst example line type (Cl 0.8; MoorDyn has no default "
        "and no amplitude dependence); Thorsen et al. 2016's C_v(A/D) curve was not retrievable here",
        "Excitation coefficient C_v against the cross-flow amplitude ratio A/D: 1 to 4 points [A/D, C_v], "
        "increasing A/D, piecewise linear, constant beyond the ends (one point: a constant).")
    phi0: float = _f(0.0, "rad", "assumed (MoorDyn spreads its nodes' start phases over 0-2 pi)",
                     "Initial phase of the vortex force.", allow_inf_nan=False)
    cv_inline: float = _f(0.0, "-", "Ulveseter et al. 2018/2019 (in-line extension); their coefficients were not "
                          "retrievable here, so 0 (off) by default",
                          "In-line vortex-force coefficient C_v,x: C_D += C_v,x cos(2 phi + inline_phase), an in-line "
                          "force phase-locked at twice the cross-flow phase.", ge=0, allow_inf_nan=False)
    inline_phase: float = _f(0.0, "rad", "assumed (no published value retrieved)",
                             "Phase offset theta_x of the in-line vortex force against 2 phi.", allow_inf_nan=False)

    @field_validator("cv_curve")
    @classmethod
    def _curve(cls, v):
        if not 1 <= len(v) <= 4:
            raise ValueError(f"1 to 4 points [A/D, C_v], got {len(v)}")
        for a, c in v:
            if not (np.isfinite(a) and np.isfinite(c)) or a < 0 or c < 0:
                raise ValueError(f"A/D and C_v must be finite and >= 0, got [{a}, {c}]")
        if any(b[0] <= a[0] for a, b in zip(v, v[1:])):
            raise ValueError("A/D must increase from point to point")
        return v


# Onset of vortex shedding behind a fixed circular cylinder (Hopf bifurcation): Re_c = 47 (Provansal,
# Mathis & Boyer 1987, J. Fluid Mech. 182, 1; Williamson 1996, Annu. Rev. Fluid Mech. 28, 477)
SHEDDING_ONSET_RE = 47.0


# Named wake-oscillator coefficient sets.  Values a case file sets explicitly win over the set.
# A set may also give the hydro-level fields HYDRO_SET_FIELDS (cfd2d: the flow solver's own drag,
# Strouhal number and drag amplification).
HYDRO_SET_FIELDS = ("cd", "strouhal", "drag_amplification")
COEFFICIENT_SETS = {name: _load_set(DATA_DIR / "coefficient_sets.json", name)
                    for name in ("literature", "calibrated", "cfd2d")}
# the sync model (hydro.model: sync) fitted to the flow solver's forced-motion data at D/dx 24: its
# fixed body's C_D and St, the drag amplification, and hydro.sync (band, C_v(A/D), in-line force);
# the wake oscillators as in the calibrated set.  `python -m moorsweep.studies.fit_sync`
# (docs/sync_cfd24.md, docs/sync_cfd24.csv)
COEFFICIENT_SETS["cfd24"] = {**COEFFICIENT_SETS["calibrated"], **_load_set(SYNC_CFD24_PATH)}


class Hydro(Strict):
    """Reduced-order hydrodynamic force on the AUV slice (replaces Hu 2025's Fluent CFD)."""

    coefficients: Literal["calibrated", "literature", "cfd2d", "cfd24"] = _f(
        "calibrated", "-", "docs/calibration.md; Facchinetti et al. 2004; docs/cfd2d.md; docs/sync_cfd24.md",
        "Named coefficient set: calibrated (Griffin plot, m* 0.9), literature (Facchinetti 2004), cfd2d (the 2-D "
        "flow solver moorsweep.cfd at D/dx 16, fitted to its forced-motion data, docs/cfd2d.md; also sets cd, "
        "strouhal and drag_amplification), cfd24 (for hydro.model sync: hydro.sync fitted to the flow solver's "
        "forced-motion data at D/dx 24, the design map's grid, docs/sync_cfd24.md; also sets cd, strouhal and "
        "drag_amplification; the wake oscillators keep the calibrated set's values).  Fields a case file gives "
        "explicitly (under cross_flow/in_line/sync, or cd, strouhal, drag_amplification) override the set.")

    @model_validator(mode="before")
    @classmethod
    def _fill_set(cls, data):
        if not isinstance(data, dict):
            return data
        name = data.get("coefficients", "calibrated")
        preset = COEFFICIENT_SETS.get(name)
        if preset is None:
            return data  # the Literal check reports the bad name
        data = dict(data)
        for section, vals in preset.items():
            if section in HYDRO_SET_FIELDS:  # a hydro-level value: the case file's own wins
                data.setdefault(section, vals)
                continue
            given = data.get(section)
            if given is None:
                data[section] = dict(vals)
            elif isinstance(given, dict):
                data[section] = {**vals, **given}
        return data

    model: str = _f(
        "wake2dof", "-", "Facchinetti et al. 2004 (wake2dof); docs/cfd.md (cfd); moorsweep.app.registry",
        "A registered hydrodynamic model (moorsweep.app.registry): none: no force; morison: drag + added mass; "
        "wake2dof: morison + wake oscillators; sync: morison + a synchronisation-type vortex force (Thorsen et al. "
        "2016, settings under hydro.sync); cfd: the 2-D flow solver moorsweep.cfd coupled every step "
        "(settings under cfd:, implicit integrator only; the statics use the morison mean drag cd); and any "
        "model a plugin registers.")

    @field_validator("model")
    @classmethod
    def _registered(cls, v):
        from moorsweep.app import registry

        known = registry.names()
        if v not in known:
            hint = difflib.get_close_matches(v, known, n=1)
            raise ValueError(f"unknown model {v!r}" + (f" (did you mean {hint[0]!r}?)" if hint else "")
                             + f"; known: {', '.join(known)}")
        return v
    cd: float = _f(1.2, "-", "subcritical fixed cylinder (Zdravkovich 1997, Flow Around Circular Cylinders; Blevins 1990); hydro.coefficients cfd2d: the 2-D CFD's "
                   "fixed body at D/dx 16 (docs/cfd2d.md, docs/forced_fixed.csv)", "Mean drag coefficient C_D0.",
                   ge=0, allow_inf_nan=False)
    strouhal: float = _f(0.2, "-", "Facchinetti et al. 2004; hydro.coefficients cfd2d: the 2-D CFD's fixed body at "
                         "D/dx 16 (docs/cfd2d.md, docs/forced_fixed.csv)", "Strouhal number.", gt=0, le=1.0,
                         allow_inf_nan=False)
    drag_amplification: Literal["none", "blevins", "vandiver"] = _f(
        "none", "-", "Blevins 1990; Vandiver 1983; hydro.coefficients cfd2d: the option that best fits the 2-D CFD's "
        "forced cross-flow map (docs/cfd2d.md)",
        "Mean-drag amplification with the running cross-flow amplitude: none, blevins 1 + 2.1 A/D, "
        "vandiver 1 + 1.043 (2 A_rms/D)^0.65.")
    daf_window: float = _f(2.0, "-", "assumed: a running RMS over two shedding periods",
                           "Averaging time of the running amplitude, in Strouhal periods.", gt=0, allow_inf_nan=False)
    cross_flow: CrossFlowWake = Field(default_factory=CrossFlowWake)
    in_line: InLineWake = Field(default_factory=InLineWake)
    sync: Sync = Field(default_factory=Sync)

    @model_serializer(mode="wrap")
    def _drop_unused_sync(self, handler):
        # the sync section only matters to hydro.model sync: left out of every other resolved case, so
        # their case ids (the sha256 of the resolved case) are the same as before the section existed
        data = handler(self)
        if isinstance(data, dict) and self.model != "sync":
            data.pop("sync", None)
        return data


CFD_GAP_D = 1.0  # water between the body and an inlet, outlet or side wall, at least [D] (issue 22 item 4)
MAX_CFD_CELLS = 4_000_000  # grid cap: ~0.7 GB of float64 work arrays, ~0.5 s per step on 2 cores (docs/cfd.md §4)


class Cfd(Strict):
    """2-D flow solver settings (``hydro.model: cfd``; moorsweep.cfd.CFDSettings, docs/cfd.md)."""

    cells_per_d: int = _f(24, "-", "issue 10 (D/dx >= 24); docs/cfd.md §3 convergence table; at least 6: D/dx 4 "
                          "fails the immersed-boundary factorisation (LinAlgError, issue 22 item 4)",
                          "Grid cells per AUV diameter D/dx.", ge=6, le=64)
    length_d: float = _f(38.74, "D", "Hu 2025 section 3.1 (38.74 D x 23 D)",
                         "Domain length along the current, in AUV diameters (at most 1000).", gt=0, le=1000.0,
                         allow_inf_nan=False)
    width_d: float = _f(23.0, "D", "Hu 2025 section 3.1 (blockage D/b = 0.0435)",
                        "Domain width across the current, in AUV diameters (3 to 1000: a diameter of water on each "
                        "side of the body).", gt=0, le=1000.0, allow_inf_nan=False)
    body_x_d: float = _f(12.0, "D", "assumed (Hu 2025 gives no position; docs/cfd.md)",
                         "AUV centre distance from the inlet, in AUV diameters.", gt=0, allow_inf_nan=False)
    cfl: float = _f(0.5, "-", "docs/cfd.md §3 (CFL 0.25-0.8 change St, C_D, C_L < 0.01 %)",
                    "Advective Courant number of the flow sub-steps.", gt=0, le=1.0, allow_inf_nan=False)
    nu: float = _f(1.0e-6, "m^2/s", "Hu 2025 section 3; ITTC 7.5-02-01-03 (sea water 1.0e-6 to 1.2e-6)",
                   "Kinematic viscosity of the water.", gt=0, allow_inf_nan=False)
    snapshot_dt: float = _f(2.0, "s", "assumed: 16 frames per shedding period D/(0.2 U) = 33 s at 0.0809 m/s",
                            "Simulated time between flow snapshots (flow.npz); a whole multiple of solver.dt "
                            "(of solver.output_dt when solver.dt is automatic).", gt=0, allow_inf_nan=False)
    snapshot_stride: int = _f(2, "-", "assumed (12 points per D at D/dx 24)",
                              "Snapshots keep every n-th cell in x and y.", ge=1, le=16)
    checkpoint_dt: float = _f(50.0, "s", "assumed (~1.5 shedding periods; ~8 MB at D/dx 24)",
                              "Simulated time between flow checkpoints in the job directory.", gt=0,
                              allow_inf_nan=False)
    coupling_tol: float = _f(1e-7, "m", "docs/cfd.md §7 (measured iterations per step against the tolerance)",
                             "Strong-coupling tolerance: a step is accepted when the body's state changes by less "
                             "than this between iterations (each iteration advances the flow one step).",
                             gt=0, allow_inf_nan=False)
    max_coupling: int = _f(20, "-", "assumed", "Coupling iterations per step before the step is halved.",
                           ge=1, le=200)
    coupling_relaxation: Literal["none", "aitken"] = _f(
        "aitken", "-", "Kuettler & Wall 2008; docs/cfd.md §7", "Relaxation of the coupling fixed point.")
    marker_retraction: float | None = _f(
        None, "cells", "docs/retraction.md (calibrations on exact solutions: 0.85 impulsive potential-flow added "
        "mass, 0.375 Stokes-Wang oscillating cylinder)",
        "How far inside the AUV surface the immersed-boundary markers sit, in grid cells. Default (null): by the "
        "regime, 0.85 where the boundary layer D/sqrt(Re) is thinner than a cell (the paper's Re 4.3e4), 0.375 "
        "where it spans a cell or more (low Re); a number sets it.", ge=0.0, allow_inf_nan=False)
    backend: Literal["numba", "numpy", "cupy"] = _f(
        "numba", "-", "assumed: numba, the fastest on the CPU (docs/cfd.md §4, Array backend)",
        "Array backend of the flow step: numba (compiled loops), numpy or cupy (the same method with whole-array "
        "operations; cupy runs it on an NVIDIA GPU, pip install \"moorsweep[gpu]\"); results agree to round-off.")

    def cells(self) -> int:
        """Number of grid cells nx * ny."""
        return int(round(self.length_d * self.cells_per_d)) * int(round(self.width_d * self.cells_per_d))


class Solver(Strict):
    """Numerics of the time integration."""

    integrator: Literal["implicit", "explicit"] = _f(
        "implicit", "-", "moorsweep", "implicit: generalised-alpha (fast); explicit: RK4 reference.")
    duration: float = _f(700.0, "s", "Hu 2025 Figs 6-7 (700 s)", "Simulated time.", gt=0, le=1e6, allow_inf_nan=False)
    dt: float | None = _f(None, "s", "moorsweep default",
                          "Time step; null = automatic (implicit: min(0.05, T_St/200); explicit: half the "
                          "RK4 limit).", gt=0, allow_inf_nan=False)
    output_dt: float = _f(0.25, "s", "assumed", "Sampling interval of the time series.", gt=0, allow_inf_nan=False)
    snapshot_dt: float = _f(10.0, "s", "assumed", "Interval of cable-shape snapshots (hydro.model cfd: the flow "
                            "frames' cfd.snapshot_dt, so every flow frame has its cables).", gt=0, allow_inf_nan=False)
    initial: Literal["held", "equilibrium"] = _f(
        "held", "-", "Hu 2025 (release from (0, 0))",
        "held: AUV held at the release point, cables static, then released; equilibrium: start at rest at "
        "the static equilibrium of the whole system.")
    rho_inf: float = _f(0.6, "-", "assumed (Chung & Hulbert 1993)", "Generalised-alpha spectral radius.",
                        ge=0, le=1, allow_inf_nan=False)
    coupling_tol: float = _f(1e-10, "m", "assumed: 1/10 of the Newton tolerance (a Python provider is exact "
                             "in its inputs)",
                             "Strong coupling to a Python hydro provider (a registered model): a step is accepted "
                             "when the body's state changes by less than this between iterations. hydro.model "
                             "cfd uses its own cfd.coupling_tol.", gt=0, allow_inf_nan=False)
    max_coupling: int = _f(30, "-", "assumed", "Coupling iterations per step with a Python hydro provider "
                           "(cfd: cfd.max_coupling).", ge=1, le=200)
    coupling_relaxation: Literal["none", "aitken"] = _f(
        "none", "-", "assumed: a provider linear in the velocity converges in one iteration; Kuettler & Wall 2008 "
        "(aitken)", "Relaxation of the coupling fixed point with a Python hydro provider (cfd: "
        "cfd.coupling_relaxation).")

    @model_serializer(mode="wrap")
    def _drop_default_coupling(self, handler):
        # the coupling keys came after the job ids: left out at their defaults, so ids are unchanged
        data = handler(self)
        if isinstance(data, dict):
            for key in ("coupling_tol", "max_coupling", "coupling_relaxation"):
                if key in data and data[key] == type(self).model_fields[key].default:
                    data.pop(key)
        return data


class Analysis(Strict):
    """What the metrics are computed over."""

    window: tuple[float, float | None] | None = _f(
        None, "s", "Hu 2025 uses 500-700 s",
        "[t_start, t_end] of the analysis window; null = the last half of the run.")


class Case(Strict):
    """One moored-AUV case (the unit of a sweep)."""

    schema_version: Literal[1] = SCHEMA_VERSION
    name: str | None = Field(None, description="Case name (default: the file's stem).")

    @field_validator("name")
    @classmethod
    def _one_line_name(cls, v):  # it names folders, files and table rows (issue 22 item 21)
        if v is not None and (not v or len(v) > 200 or any(ord(c) < 32 or ord(c) == 127 for c in v)):
            raise ValueError("must be 1-200 characters of one line, without control characters")
        return v
    environment: Environment = Field(default_factory=Environment)
    current: Current = Field(default_factory=Current)
    seabed: Seabed = Field(default_factory=Seabed)
    mooring: Mooring = Field(default_factory=Mooring)
    cable: Cable = Field(default_factory=Cable)
    auv: Auv = Field(default_factory=Auv)
    hydro: Hydro = Field(default_factory=Hydro)
    cfd: Cfd = Field(default_factory=Cfd)
    solver: Solver = Field(default_factory=Solver)
    analysis: Analysis = Field(default_factory=Analysis)
    extensions: dict[str, Any] = Field(
        default_factory=dict, exclude=True,
        description="The own sections of registered hydrodynamic models (moorsweep.app.registry), each under "
        "its top-level key in the case file; validated by the model's schema.")

    @model_validator(mode="before")
    @classmethod
    def _model_sections(cls, data):
        # a registered model's own section is a top-level key of the case file: taken out here,
        # validated by the model's schema, kept in `extensions` and written back by the serialiser
        if not isinstance(data, dict):
            return data
        from moorsweep.app import registry

        own = {k: m for k, m in registry.sections().items() if k not in cls.model_fields}
        if not own or not (set(data) & set(own)):
            return data
        data = dict(data)
        ext = dict(data.get("extensions") or {})
        for key, m in own.items():
            if key in data:
                raw = data.pop(key)
                ext[key] = m.schema.model_validate(raw) if m.schema is not None else raw
        data["extensions"] = ext
        return data

    @model_serializer(mode="wrap")
    def _sections_back(self, handler, info):
        data = handler(self)
        if isinstance(data, dict):
            mode = "json" if info.mode_is_json() else "python"
            for key, val in self.extensions.items():
                data[key] = val.model_dump(mode=mode) if isinstance(val, BaseModel) else val
        return data

    @model_validator(mode="after")
    def _geometry(self):
        errs = []
        x0, y0 = self.auv.release
        if not (math.isfinite(x0) and math.isfinite(y0)):  # NaN passes every comparison below (issue 22 item 21)
            raise _GeometryErrors([("auv.release", "must be finite", list(self.auv.release))])
        for key, pair in (("mooring.springs.stiffness", self.mooring.springs.stiffness),
                          ("mooring.springs.damping_ratio", self.mooring.springs.damping_ratio)):
            if not all(math.isfinite(v) for v in pair):
                errs.append((key, "must be finite", list(pair)))
        cables = self.mooring.model == "cables"
        anchors = self.mooring.anchor_list() if cables else []
        lines = self.mooring.lines if cables else None
        lengths = self.line_values("length") if cables else []
        offsets = self.mooring.attachment_list() if cables else []
        for i, (dx, dy) in enumerate(offsets):
            if not (math.isfinite(dx) and math.isfinite(dy)):
                errs.append((f"mooring.lines.{i}.attachment", "must be finite", [dx, dy]))
            elif y0 + dy <= self.seabed.y:
                errs.append((f"mooring.lines.{i}.attachment", f"the attachment point at release (y = {y0 + dy:g} m) "
                             f"is not above the seabed (seabed.y = {self.seabed.y})", [dx, dy]))
        for i, (ax, ay) in enumerate(anchors):
            key = f"mooring.lines.{i}.anchor" if lines is not None else f"mooring.anchors.{i}"
            if not (math.isfinite(ax) and math.isfinite(ay)):
                errs.append((key, "must be finite", [ax, ay]))
                continue
            dx, dy = offsets[i]
            if not (math.isfinite(dx) and math.isfinite(dy)):
                continue
            # the line reaches from its anchor to its attachment point on the AUV at release
            dist = math.hypot(x0 + dx - ax, y0 + dy - ay)
            if dist > lengths[i] * (1.0 + MAX_STRAIN_REACH):
                lkey = (f"mooring.lines.{i}.length" if lines is not None and lines[i].length is not None
                        else "cable.length")
                where = "the release point" if (dx, dy) == (0.0, 0.0) else "its attachment point at release"
                errs.append((key,
                             f"anchor is {dist:.3f} m from {where}, farther than the cable "
                             f"can reach ({lkey} = {lengths[i]} m, max strain {MAX_STRAIN_REACH})",
                             [ax, ay]))
            if ay < self.seabed.y - 1e-9:
                errs.append((key, f"anchor lies below the seabed (seabed.y = {self.seabed.y})",
                             [ax, ay]))
        for i, ln in enumerate(lines or []):
            if ln.segments is not None and ln.segments != self.cable.segments:
                errs.append((f"mooring.lines.{i}.segments", f"must equal cable.segments ({self.cable.segments}): "
                             "every line has the same number of segments", ln.segments))
        if y0 <= self.seabed.y:
            errs.append(("auv.release", f"release point is not above the seabed (seabed.y = {self.seabed.y})",
                         list(self.auv.release)))
        if self.solver.output_dt > self.solver.duration:
            errs.append(("solver.output_dt", "is longer than solver.duration", self.solver.output_dt))
        w0 = self.analysis.window
        span = (self.solver.duration / 2 if w0 is None
                else (self.solver.duration if w0[1] is None else w0[1]) - w0[0])
        if span / self.solver.output_dt < 16:
            errs.append(("analysis.window" if w0 is not None else "solver.duration",
                         f"the analysis window ({'the last half of the run' if w0 is None else w0}) holds fewer "
                         f"than 16 output samples at solver.output_dt = {self.solver.output_dt} s",
                         list(w0) if w0 is not None else self.solver.duration))
        w = self.analysis.window
        if w is not None:
            t1 = self.solver.duration if w[1] is None else w[1]
            if not (0 <= w[0] < t1 <= self.solver.duration + 1e-9):
                errs.append(("analysis.window", f"must satisfy 0 <= start < end <= solver.duration "
                             f"({self.solver.duration})", list(w)))
        if self.solver.integrator == "explicit" and self.solver.dt is not None:
            lim = self.to_params().explicit_dt_limit()
            if self.solver.dt > lim:
                errs.append(("solver.dt", f"unstable for the explicit integrator: the cable's axial modes need "
                             f"dt <= {lim:.3g} s (RK4 limit 2.6/|lambda|max)", self.solver.dt))
        sv = self.solver
        unit, unit_key = (sv.dt, "solver.dt") if sv.dt is not None else (sv.output_dt, "solver.output_dt")
        if unit <= sv.duration and not _is_multiple(sv.duration, unit):
            errs.append(("solver.duration", f"must be a whole multiple of {unit_key} ({unit} s: "
                         f"{sv.duration / unit:.4g} of them); the run would end at a rounded time", sv.duration))
        if sv.dt is not None and sv.dt > sv.output_dt + 1e-12:
            errs.append(("solver.dt", f"is longer than solver.output_dt ({sv.output_dt})", sv.dt))
        elif sv.dt is not None:  # samples are taken every n steps: the intervals must be multiples of dt
            for key, val in (("solver.output_dt", sv.output_dt), ("solver.snapshot_dt", sv.snapshot_dt)):
                if val < sv.duration and not _is_multiple(val, sv.dt):
                    errs.append((key, f"must be a whole multiple of solver.dt ({sv.dt} s: {val / sv.dt:.4g} steps); "
                                 f"samples are taken every n steps", val))
        elif sv.snapshot_dt < sv.duration and not _is_multiple(sv.snapshot_dt, sv.output_dt):
            errs.append(("solver.snapshot_dt", f"must be a whole multiple of solver.output_dt ({sv.output_dt} s) "
                         f"when solver.dt is automatic (the step is chosen to divide solver.output_dt)",
                         sv.snapshot_dt))
        model = self.hydro_model()
        if model.check is not None:
            errs += model.check(self)
        if not model.compiled and self.solver.integrator != "implicit":
            errs = [e for e in errs if e[0] == "solver.integrator"] or [
                ("solver.integrator", f"hydro.model {model.name} needs the implicit integrator (strong coupling "
                 "through the hydro seam)", self.solver.integrator)]
            raise _GeometryErrors(errs)
        if errs:
            raise _GeometryErrors(errs)
        return self

    def hydro_model(self):
        """The registry entry of ``hydro.model`` (:class:`moorsweep.app.registry.HydroModel`)."""
        from moorsweep.app import registry

        return registry.get(self.hydro.model)

    def section(self, key: str):
        """A registered model's own case section (validated by its schema), or None when absent."""
        return self.extensions.get(key)

    def _cfd_errors(self) -> list:
        """Input errors of a ``hydro.model: cfd`` case."""
        errs, c, sv = [], self.cfd, self.solver
        if sv.integrator != "implicit":
            errs.append(("solver.integrator", "hydro.model cfd needs the implicit integrator (strong coupling "
                         "through the hydro seam)", sv.integrator))
        if self.current.ramp_time != 0.0:
            errs.append(("current.ramp_time", "must be 0 with hydro.model cfd (the flow solver starts in the "
                         "steady current)", self.current.ramp_time))
        if self.current.velocity <= 0.0:
            errs.append(("current.velocity", "must be > 0 with hydro.model cfd", self.current.velocity))
        elif self.current.shape is not None:
            ys, fs = zip(*self.current.shape)
            if float(np.interp(self.auv.release[1], ys, fs)) <= 0.0:
                errs.append(("current.shape", "must give a current > 0 at the AUV's release height with "
                             "hydro.model cfd (the flow solver's inflow)", self.current.shape))
        if c.cells() > MAX_CFD_CELLS:
            errs.append(("cfd.cells_per_d", f"grid of {c.cells():,} cells ({c.length_d} D x {c.width_d} D at "
                         f"{c.cells_per_d} cells per D) exceeds the cap of {MAX_CFD_CELLS:,} cells",
                         c.cells_per_d))
        if c.marker_retraction is not None and c.marker_retraction >= 0.5 * c.cells_per_d:
            errs.append(("cfd.marker_retraction", f"must be below the body radius in cells ({0.5 * c.cells_per_d:g} "
                         f"at cfd.cells_per_d = {c.cells_per_d})", c.marker_retraction))
        if not CFD_GAP_D + 0.5 <= c.body_x_d <= c.length_d - CFD_GAP_D - 0.5:  # issue 22 item 4
            errs.append(("cfd.body_x_d", f"must keep the body inside the domain with {CFD_GAP_D:g} D of water before "
                         f"and after it: {CFD_GAP_D + 0.5:g} <= cfd.body_x_d <= cfd.length_d - {CFD_GAP_D + 0.5:g} "
                         f"= {c.length_d - CFD_GAP_D - 0.5:g}", c.body_x_d))
        if c.width_d < 2 * CFD_GAP_D + 1.0:
            errs.append(("cfd.width_d", f"must be at least {2 * CFD_GAP_D + 1.0:g} D: {CFD_GAP_D:g} D of water on "
                         f"each side of the body", c.width_d))
        unit, unit_key = (sv.dt, "solver.dt") if sv.dt is not None else (sv.output_dt, "solver.output_dt")
        for key, val in (("cfd.snapshot_dt", c.snapshot_dt), ("cfd.checkpoint_dt", c.checkpoint_dt)):
            if val < sv.duration and not _is_multiple(val, unit):
                errs.append((key, f"must be a whole multiple of {unit_key} ({unit} s: {val / unit:.4g} of them); "
                             f"the coupled steps end on multiples of it", val))
        return errs

    def cfd_settings(self):
        """The :class:`moorsweep.cfd.CFDSettings` of this case (the app layer builds the provider)."""
        from moorsweep.cfd.solver import CFDSettings

        c = self.cfd
        return CFDSettings(length_d=c.length_d, width_d=c.width_d, body_x_d=c.body_x_d, cells_per_d=c.cells_per_d,
                           cfl=c.cfl, nu=c.nu, rho=self.environment.rho, snapshot_dt=c.snapshot_dt,
                           snapshot_stride=c.snapshot_stride, checkpoint_dt=c.checkpoint_dt, backend=c.backend,
                           marker_retraction=c.marker_retraction)

    # ---- conversions ------------------------------------------------------------------------
    def line_values(self, key: str) -> list:
        """``cable.<key>`` of every line (its own value in ``mooring.lines`` or the shared one)."""
        shared = getattr(self.cable, key)
        if self.mooring.lines is None:
            return [shared] * len(self.mooring.anchors)
        return [shared if getattr(ln, key) is None else getattr(ln, key) for ln in self.mooring.lines]

    def slice_mass(self) -> float:
        """Mass of the simulated slice [kg]."""
        return self.auv.mass * self.auv.slice_span / self.auv.length

    def displaced_net_buoyancy(self) -> float:
        """rho g V - m g of the slice [N]."""
        e = self.environment
        vol = math.pi * self.auv.diameter**2 / 4.0 * self.auv.slice_span
        return (e.rho * vol - self.slice_mass()) * e.g

    def net_buoyancy(self) -> float:
        """Net buoyancy used by the model [N]."""
        return self.auv.net_buoyancy if self.auv.buoyancy == "given" else self.displaced_net_buoyancy()

    def displaced_fraction(self) -> float:
        """Fraction of the slice's circumscribing cylinder (pi D^2/4 x slice_span) a hull must
        displace to give ``auv.net_buoyancy``: (m g + B) / (rho g V) [-] (0.917 for Hu's data)."""
        e = self.environment
        vol = math.pi * self.auv.diameter**2 / 4.0 * self.auv.slice_span
        return (self.slice_mass() * e.g + self.auv.net_buoyancy) / (e.rho * e.g * vol)

    def buoyancy_warning(self) -> str | None:
        """A neutral note when the given net buoyancy differs from rho g V - m g of the full
        cylinder (Hu 2025's does: an AUV hull displaces less than its circumscribing cylinder)."""
        if self.auv.buoyancy != "given":
            return None
        disp = self.displaced_net_buoyancy()
        if abs(disp - self.auv.net_buoyancy) > 0.05 * max(abs(disp), 1.0):
            return (f"auv.net_buoyancy = {self.auv.net_buoyancy:g} N (used, auv.buoyancy: given) is the net buoyancy "
                    f"of a hull displacing {100 * self.displaced_fraction():.1f} % of the slice's D = "
                    f"{self.auv.diameter} m cylinder (m = {self.slice_mass():.1f} kg); auv.buoyancy: displaced uses "
                    f"the full cylinder, rho g V - m g = {disp:.1f} N.")
        return None

    def to_params(self) -> SystemParams:
        """The plain physical parameters of this case."""
        a, c, h = self.auv, self.cable, self.hydro
        cables = self.mooring.model == "cables"

        def cable(key):  # shared value, or one per line when mooring.lines is used
            if self.mooring.lines is None or not cables:
                return getattr(c, key)
            return np.array(self.line_values(key), float)

        return SystemParams(
            anchors=np.array(self.mooring.anchor_list() if cables else [], float).reshape(-1, 2),
            attachments=(np.array(self.mooring.attachment_list(), float).reshape(-1, 2)
                         if cables and self.mooring.has_offsets() else np.zeros(2)),
            release=tuple(a.release),
            rho=self.environment.rho, g=self.environment.g,
            current=self.current.velocity, current_ramp=self.current.ramp_time,
            current_shape=np.array(self.current.shape_array(), float), current_tide=self.current.tide_tuple(),
            seabed_y=self.seabed.y, seabed_stiffness=self.seabed.stiffness, seabed_damping=self.seabed.damping,
            length=cable("length"), segments=c.segments, mass_per_length=cable("mass_per_length"),
            cable_diameter=cable("diameter"), axial_stiffness=cable("axial_stiffness"),
            damping_ratio=cable("damping_ratio"), cdn=cable("cdn"), cdt=cable("cdt"), can=cable("can"),
            cat=cable("cat"),
            body_mass=self.slice_mass(), body_diameter=a.diameter, body_span=a.slice_span,
            body_ca=a.added_mass_coeff, slice_fraction=a.slice_span / a.length,
            net_buoyancy=self.net_buoyancy(),
            hydro_model=self.hydro_model().core_model, cd=h.cd, cl0=h.cross_flow.cl0, eps_y=h.cross_flow.eps,
            a_y=h.cross_flow.coupling, q0=h.cross_flow.q0, inline_wake=h.in_line.enabled,
            cd_osc=h.in_line.cd_osc, eps_x=h.in_line.eps, a_x=h.in_line.coupling, p0=h.in_line.p0,
            strouhal=h.strouhal, drag_amplification=h.drag_amplification, daf_window=h.daf_window,
            shedding_onset_speed=SHEDDING_ONSET_RE * self.cfd.nu / a.diameter,
            sync_f0=h.sync.f0, sync_df=h.sync.df, sync_cv_curve=tuple(tuple(x) for x in h.sync.cv_curve),
            sync_phi0=h.sync.phi0, sync_cv_inline=h.sync.cv_inline, sync_inline_phase=h.sync.inline_phase,
            spring_stiffness=tuple(self.mooring.springs.stiffness) if self.mooring.model == "springs" else (0.0, 0.0),
            spring_damping_ratio=tuple(self.mooring.springs.damping_ratio),
            fix_x=self.mooring.model == "springs" and self.mooring.springs.fix_x,
        )

    def to_settings(self) -> SolverSettings:
        """The numerical settings of this case, as written (``dt`` None when automatic)."""
        s = self.solver
        return SolverSettings(duration=s.duration, integrator=s.integrator, dt=s.dt, output_dt=s.output_dt,
                              snapshot_dt=s.snapshot_dt, initial=s.initial, rho_inf=s.rho_inf,
                              coupling_tol=s.coupling_tol, max_coupling=s.max_coupling,
                              coupling_relaxation=s.coupling_relaxation)

    def run_settings(self) -> SolverSettings:
        """The settings a run uses: :meth:`to_settings` with an automatic step (``solver.dt: null``)
        resolved to the core's choice shrunk to the nearest step that divides ``solver.output_dt``,
        so every sample falls at the time asked for (``moorsweep run`` uses these).

        Do not derive settings for another integrator from these (their ``dt`` is set): use
        :meth:`to_settings`.
        """
        st = self.to_settings()
        if st.dt is None:
            from dataclasses import replace

            from moorsweep.core.model import choose_dt

            auto = choose_dt(self.to_params(), st)
            st = replace(st, dt=st.output_dt / math.ceil(st.output_dt / auto - MULTIPLE_RTOL))
        return st


MULTIPLE_RTOL = 1e-9  # relative round-off allowed in "a multiple of dt" (one division: ~1e-16)


def _is_multiple(value: float, step: float) -> bool:
    n = value / step
    return abs(n - round(n)) <= MULTIPLE_RTOL * max(1.0, n)


def schema_unit(key: str) -> str:
    """The SI unit the schema gives a dotted case key (``current.velocity`` -> ``m/s``); ``""``
    for an unknown key, a list index is skipped (``mooring.lines.0.length`` -> ``m``)."""
    model: Any = Case
    field = None
    for part in key.split("."):
        if part.isdigit():
            continue
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            return ""
        field = fields[part]
        ann = field.annotation
        # the next level: the field's own model (through Optional / list[...])
        args = [a for a in (typing.get_args(ann) or (ann,)) if a is not type(None)]
        nxt = [a for a in args + [x for a in args for x in typing.get_args(a)] if isinstance(a, type) and issubclass(a, BaseModel)]
        model = nxt[0] if nxt else None
    extra = field.json_schema_extra if field is not None else None
    return str(extra.get("unit", "")) if isinstance(extra, dict) else ""


def default_params(**overrides) -> SystemParams:
    """The schema's default system (``Case().to_params()``) with ``overrides`` applied (any
    :class:`SystemParams` field).  The one way to get a default system: SystemParams itself has
    no defaults, so the schema's values (and their documented sources) are the only ones."""
    from dataclasses import replace

    return replace(Case().to_params(), **overrides)


class _GeometryErrors(ValueError):
    def __init__(self, errs):
        self.errs = errs
        super().__init__("; ".join(f"{k}: {m}" for k, m, _ in errs))


# ---- loading and error reports ------------------------------------------------------------------


def _short(value: Any) -> str:
    if not _small(value, 200):  # repr of a huge (alias-expanded) value would cost its whole size (issue 22 item 5)
        import reprlib

        r = reprlib.Repr()
        r.maxlevel, r.maxlist, r.maxtuple, r.maxdict, r.maxstring, r.maxother = 2, 4, 4, 4, 40, 40
        s = r.repr(value)
    else:
        s = repr(value)
    return s if len(s) <= 60 else s[:57] + "..."


def _small(value: Any, budget: int) -> bool:
    """Whether ``value`` holds at most ``budget`` items and strings of at most ``budget`` characters
    (visits at most ``budget`` items)."""
    from itertools import islice

    stack = [value]
    while stack:
        v = stack.pop()
        budget -= 1
        if budget < 0:
            return False
        if isinstance(v, dict):
            stack.extend(islice(v.keys(), budget + 1))
            stack.extend(islice(v.values(), budget + 1))
        elif isinstance(v, (list, tuple, set)):
            stack.extend(islice(v, budget + 1))
        elif isinstance(v, (str, bytes)) and len(v) > 200:
            return False
    return True


def _fields_at(model: type[BaseModel], loc: tuple) -> list[str]:
    """Names of the fields allowed at the parent of ``loc`` (for did-you-mean hints)."""
    cls = model
    for part in loc[:-1]:
        if isinstance(part, int) or cls is None:
            return []
        f = cls.model_fields.get(part)
        ann = getattr(f, "annotation", None)
        cls = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
    return list(cls.model_fields) if cls is not None else []


# the member tags pydantic puts into the location of a union's errors ('str', 'dict[any,any]', 'list[...]')
_UNION_TAG = re.compile(r"^(str|int|float|bool|none|list|dict|tuple|[a-z-]+\[.*\])$")  # not "set": a sweep-file key


def format_validation_error(err: ValidationError, source: str, model: type[BaseModel] = Case,
                            prefix: str = "") -> list[str]:
    """One line per problem: ``FILE: key.path: reason (got VALUE)``."""
    lines = []
    for e in err.errors():
        loc = tuple(e.get("loc", ()))
        inner = getattr(e.get("ctx", {}).get("error"), "errs", None) if e.get("ctx") else None
        if inner:
            for key, msg, val in inner:
                lines.append(f"{source}: {prefix}{key}: {msg} (got {_short(val)})")
            continue
        loc = tuple(p for p in loc if not _UNION_TAG.match(str(p)))  # 'case.dict[any,any]' -> 'case' (issue 22)
        key = ".".join(str(p) for p in loc) or "(top level)"
        msg = e.get("msg", "invalid").removeprefix("Value error, ")
        if e.get("type") == "extra_forbidden" and loc:
            msg = "unknown key"
            hint = difflib.get_close_matches(str(loc[-1]), _fields_at(model, loc), n=1)
            if hint:
                parent = ".".join(str(p) for p in loc[:-1])
                msg += f"; did you mean '{(parent + '.') if parent else ''}{hint[0]}'?"
        lines.append(f"{source}: {prefix}{key}: {msg} (got {_short(e.get('input'))})")
    return list(dict.fromkeys(lines))


class YamlLoader(LimitsMixin, yaml.SafeLoader):
    """PyYAML's safe loader with the YAML 1.2 (core schema) numbers, and the limits of
    :mod:`moorsweep.app.limits` (nesting depth, duplicate keys; alias expansion in :func:`load_yaml_text`).

    PyYAML implements YAML 1.1, where an exponent needs a dot and a sign (``1.0e+7``, so
    ``1.0e7`` is the *string* '1.0e7'), ``1:30`` is the base-60 integer 90, ``010`` is octal 8
    and ``0b11`` binary.  Here ints are decimal (or ``0x``/``0o``), ``1e7`` and ``1.0e7`` are
    floats, and ``1:2`` stays a string, which the strict schema then rejects with its key.
    """


_INT, _FLOAT = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
YamlLoader.yaml_implicit_resolvers = {
    ch: [(tag, rx) for tag, rx in lst if tag not in (_INT, _FLOAT)]
    for ch, lst in yaml.SafeLoader.yaml_implicit_resolvers.items()}
YamlLoader.add_implicit_resolver(
    _INT, re.compile(r"^(?:[-+]?[0-9][0-9_]*|0x[0-9a-fA-F_]+|0o[0-7_]+)$"), list("-+0123456789"))
YamlLoader.add_implicit_resolver(
    _FLOAT,
    re.compile(r"^(?:[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?|[0-9][0-9_]*[eE][-+]?[0-9]+"
               r"|\.[0-9_]+(?:[eE][-+]?[0-9]+)?)|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
    list("-+0123456789."))


def _construct_int(loader, node):
    """YAML 1.2 ints: decimal (leading zeros allowed, 010 = 10), 0x hex, 0o octal."""
    text = loader.construct_scalar(node).replace("_", "")
    if text.startswith("0o"):
        return int(text[2:], 8)
    if text.startswith("0x"):
        return int(text[2:], 16)
    return int(text, 10)


YamlLoader.add_constructor(_INT, _construct_int)


def load_yaml_text(text: str):
    """Parse YAML text with :class:`YamlLoader`, within the limits of :mod:`moorsweep.app.limits`."""
    return _load_limited(text, YamlLoader)  # a SafeLoader subclass


def read_yaml(path: Path) -> dict:
    """Parse a YAML mapping; any problem is a ConfigError naming the file."""
    path = Path(path)
    try:
        raw = read_limited(path)  # a regular file within MAX_FILE_BYTES (issue 22 item 9)
    except OSError as exc:
        raise ConfigError([f"{path}: (file): cannot read: {exc.strerror}"]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError([f"{path}: (file): not a UTF-8 text file (got binary data)"]) from None
    try:
        data = load_yaml_text(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown position"
        if isinstance(exc, LimitError):
            raise ConfigError([f"{path}: (file): refused at {where}: {exc.problem}"]) from None
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError([f"{path}: (file): YAML syntax error at {where}: {problem}"]) from None
    if data is None:
        raise ConfigError([f"{path}: (file): empty file (expected a mapping of case keys)"])
    if not isinstance(data, dict):
        raise ConfigError([f"{path}: (top level): expected a mapping of keys (got {type(data).__name__})"])
    return data


def validate_case(data: dict, source: str, prefix: str = "") -> Case:
    """Validate a case mapping; raises ConfigError with one line per problem."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return Case.model_validate(data)
    except ValidationError as err:
        raise ConfigError(format_validation_error(err, source, Case, prefix)) from None


def load_case(path: Path) -> Case:
    """Read and validate a case file; its name defaults to the file's stem."""
    path = Path(path)
    data = read_yaml(path)
    case = validate_case(data, str(path))
    if case.name is None:
        case = case.model_copy(update={"name": path.stem})
    return case
