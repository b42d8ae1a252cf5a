"""The parameter set of the NL2D-EWC (MODEL.md §4): one typed, immutable record.

Every field is SI; the defaults are the paper's Tabs 1-3 with the readings of
MODEL.md (f = 0.137 m, c_xr = 200 000 N/m, the unladen m_s = 50 kg). The
undeformed spring length l_0 is not a field: it is a property of the chair's
geometry computed by `model.design_spring_length` (MODEL.md §3).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np


USER_MASS = 80.0  # kg, the user of the paper's Tab. 9, added to m_s on request


class ParameterError(ValueError):
    """An invalid parameter value; `name` is the parameter, `reason` says why."""

    def __init__(self, name: str, reason: str):
        super().__init__(f"{name}: {reason}")
        self.name, self.reason = name, reason


# name: (default, unit, description, rule); rule is "positive", "nonnegative" or "finite".
# MAGNITUDE caps |value| per unit: far beyond any wheelchair, so a value over it is a typo or an
# attack (c_zf = 1e300 used to fail later, as "no static equilibrium", naming m_s).
_SPEC = {
    "m_s": (50.0, "kg", "sprung mass: seat, frame, batteries (unladen)", "positive"),
    "m_c": (2.0, "kg", "control (trailing) arm mass", "positive"),
    "m_ft": (4.0, "kg", "front tyre mass", "positive"),
    "m_rt": (8.0, "kg", "rear tyre mass", "positive"),
    "theta_c": (0.6, "kg m^2", "control arm inertia about its centre of mass", "positive"),
    "theta_rt": (0.5, "kg m^2", "rear tyre spin inertia", "positive"),
    "theta_ft": (0.5, "kg m^2", "front tyre spin inertia", "positive"),
    "K_s": (10_000.0, "N/m", "suspension spring stiffness", "positive"),
    "N_s": (2_150.0, "N s/m", "suspension damper coefficient", "nonnegative"),
    "c_xr": (200_000.0, "N/m", "rear tyre longitudinal stiffness", "nonnegative"),
    "d_xr": (1_500.0, "N s/m", "rear tyre longitudinal damping", "nonnegative"),
    "c_zr": (98_700.0, "N/m", "rear tyre vertical stiffness", "positive"),
    "c_xf": (200_000.0, "N/m", "front tyre longitudinal stiffness", "nonnegative"),
    "d_xf": (1_500.0, "N s/m", "front tyre longitudinal damping", "nonnegative"),
    "c_zf": (98_700.0, "N/m", "front tyre vertical stiffness", "positive"),
    "r0_r": (0.173, "m", "rear tyre unloaded radius", "positive"),
    "r0_f": (0.085, "m", "front tyre unloaded radius", "positive"),
    "l": (0.210, "m", "arm joint B_c to the arm's centre of mass", "positive"),
    "d": (0.266, "m", "arm joint B_c to the rear wheel centre", "positive"),
    "a": (0.383, "m", "sprung-mass centre down to the arm joint B_c", "finite"),
    "b": (0.574, "m", "height of the sprung-mass centre above the road at z = 0", "positive"),
    "n": (0.489, "m", "sprung-mass centre down to the front wheel centre", "finite"),
    "h": (0.087, "m", "height of the upper spring mount D above the sprung-mass centre", "finite"),
    "f": (0.137, "m", "distance of D behind the sprung-mass centre (Tab. 2 prints 1.37)", "finite"),
    "d2": (0.300, "m", "front wheel centre ahead of the sprung-mass centre", "positive"),
    "e": (0.280, "m", "arm joint B_c to the lower spring mount E", "positive"),
    "g": (9.81, "m/s^2", "gravitational acceleration", "nonnegative"),
    # Both models; 0 is the paper's tyre, which has no damping (MODEL.md §12).
    "d_zf": (0.0, "N s/m", "front tyre vertical damping (it only pushes)", "nonnegative"),
    "d_zr": (0.0, "N s/m", "rear tyre vertical damping (it only pushes)", "nonnegative"),
    # The pitch model only (PITCH_ONLY): the chassis pitches and the user is a body of its own.
    "k_s": (0.30, "m", "radius of gyration of the sprung mass in pitch, Theta_S = m_s k_s^2", "positive"),
    "k_u": (0.30, "m", "radius of gyration of the user in pitch, Theta_u = m_u k_u^2", "positive"),
    "user_x": (0.0, "m", "the user's centre of mass (the seat point) ahead of the sprung-mass centre S", "finite"),
    "user_z": (0.0, "m", "the user's centre of mass (the seat point) above the sprung-mass centre S", "finite"),
    "m_u": (0.0, "kg", "the user's mass, seated on the sprung mass (the scenario's user mass adds to it)",
            "nonnegative"),
}
# The parameters that only the pitch model reads (MODEL.md §12); the paper model refuses them.
PITCH_ONLY: tuple[str, ...] = ("k_s", "k_u", "user_x", "user_z", "m_u")

MAGNITUDE: dict[str, float] = {"kg": 1_000.0, "kg m^2": 100.0, "N/m": 1e8, "N s/m": 1e6, "m": 5.0, "m/s^2": 100.0}

PARAMETER_NAMES: tuple[str, ...] = tuple(_SPEC)
PARAMETER_INFO: dict[str, tuple[str, str]] = {k: (v[1], v[2]) for k, v in _SPEC.items()}
PARAMETER_RULES: dict[str, str] = {k: v[3] for k, v in _SPEC.items()}  # "positive", "nonnegative" or "finite"
INDEX = {name: i for i, name in enumerate(PARAMETER_NAMES)}
MODELS: dict[str, str] = {
    "paper": "the paper's NL2D-EWC (MODEL.md §2-5): the sprung mass heaves, the user's mass is added to it",
    "pitch": "the pitching chair (MODEL.md §12): the sprung mass heaves and pitches, the user is a body seated on it",
}
MODEL_PARAMETERS: dict[str, tuple[str, ...]] = {
    "paper": tuple(k for k in PARAMETER_NAMES if k not in PITCH_ONLY), "pitch": PARAMETER_NAMES}
L0 = len(PARAMETER_NAMES)  # index of l_0 in the vector that the equations read
X_F0, X_R0 = L0 + 1, L0 + 2  # the pitch model's vector: then the start equilibrium's tyre centres' x


def _check(name: str, value: float) -> None:
    rule = _SPEC[name][3]
    if not math.isfinite(value):
        raise ParameterError(name, f"must be a finite number, got {value!r}")
    if rule == "positive" and value <= 0:
        raise ParameterError(name, f"must be > 0, got {value!r}")
    if rule == "nonnegative" and value < 0:
        raise ParameterError(name, f"must be >= 0, got {value!r}")
    unit = _SPEC[name][1]
    if abs(value) > MAGNITUDE[unit]:
        raise ParameterError(name, f"must be at most {MAGNITUDE[unit]:g} {unit} in size, got {value!r}")


@dataclass(frozen=True)
class Parameters:
    """NL2D-EWC parameters (SI units; see PARAMETER_INFO for each field's unit and meaning)."""

    m_s: float = _SPEC["m_s"][0]
    m_c: float = _SPEC["m_c"][0]
    m_ft: float = _SPEC["m_ft"][0]
    m_rt: float = _SPEC["m_rt"][0]
    theta_c: float = _SPEC["theta_c"][0]
    theta_rt: float = _SPEC["theta_rt"][0]
    theta_ft: float = _SPEC["theta_ft"][0]
    K_s: float = _SPEC["K_s"][0]
    N_s: float = _SPEC["N_s"][0]
    c_xr: float = _SPEC["c_xr"][0]
    d_xr: float = _SPEC["d_xr"][0]
    c_zr: float = _SPEC["c_zr"][0]
    c_xf: float = _SPEC["c_xf"][0]
    d_xf: float = _SPEC["d_xf"][0]
    c_zf: float = _SPEC["c_zf"][0]
    r0_r: float = _SPEC["r0_r"][0]
    r0_f: float = _SPEC["r0_f"][0]
    l: float = _SPEC["l"][0]  # noqa: E741  (the paper's symbol)
    d: float = _SPEC["d"][0]
    a: float = _SPEC["a"][0]
    b: float = _SPEC["b"][0]
    n: float = _SPEC["n"][0]
    h: float = _SPEC["h"][0]
    f: float = _SPEC["f"][0]
    d2: float = _SPEC["d2"][0]
    e: float = _SPEC["e"][0]
    g: float = _SPEC["g"][0]
    d_zf: float = _SPEC["d_zf"][0]
    d_zr: float = _SPEC["d_zr"][0]
    k_s: float = _SPEC["k_s"][0]
    k_u: float = _SPEC["k_u"][0]
    user_x: float = _SPEC["user_x"][0]
    user_z: float = _SPEC["user_z"][0]
    m_u: float = _SPEC["m_u"][0]

    def __post_init__(self):
        for name in PARAMETER_NAMES:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(name, f"must be a number, got {value!r}")
            _check(name, float(value))
            object.__setattr__(self, name, float(value))
        # The rear tyre must be able to reach the ground: some arm angle puts its
        # centre r0_r above the road when z = 0 (the design condition of MODEL.md §3).
        if abs(self.r0_r - (self.b - self.a)) >= self.d:
            raise ParameterError(
                "d", f"the rear tyre cannot touch the ground: |r0_r - (b - a)| = "
                f"{abs(self.r0_r - (self.b - self.a)):.4g} m must be < d = {self.d:.4g} m")
        if self.b - self.n <= 0:
            raise ParameterError("n", "the front wheel centre must be above the road (b - n > 0)")

    def replace(self, **overrides: float) -> "Parameters":
        """A copy with some values changed; unknown names raise ParameterError."""
        for name in overrides:
            if name not in INDEX:
                raise ParameterError(name, f"unknown parameter; known: {' '.join(PARAMETER_NAMES)}")
        return dataclasses.replace(self, **overrides)

    def with_user(self, user_mass: float = USER_MASS) -> "Parameters":
        """The chair carrying its user: the user's mass added to the sprung mass."""
        return self.replace(m_s=self.m_s + user_mass)

    @property
    def total_mass(self) -> float:
        return self.m_s + self.m_c + self.m_ft + self.m_rt

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    def array(self) -> np.ndarray:
        """The values in PARAMETER_NAMES order (no l_0)."""
        import numpy as np  # here, not at the top: fields.py (the CLI's --help) reads this module without numpy

        return np.array([getattr(self, k) for k in PARAMETER_NAMES])

    @classmethod
    def from_array(cls, values) -> "Parameters":
        """The inverse of `array` (extra trailing entries, such as l_0, are ignored)."""
        return cls(**{k: float(v) for k, v in zip(PARAMETER_NAMES, values)})
