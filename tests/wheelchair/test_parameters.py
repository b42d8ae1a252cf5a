"""The parameter record: the paper's values (MODEL.md §4) and its validation."""

import dataclasses
import math

import pytest

from wheelchair.parameters import MODEL_PARAMETERS, MODELS, PARAMETER_INFO, PARAMETER_NAMES, USER_MASS, ParameterError, Parameters

# MODEL.md §4, typed in from the page (f = 0.137 m and c_xr = 200 000 N/m are its readings of Tab. 1-2).
MODEL_MD = dict(
    m_s=50, m_c=2, m_rt=8, m_ft=4, theta_c=0.6, theta_rt=0.5, theta_ft=0.5, K_s=10_000, N_s=2_150,
    c_xr=200_000, d_xr=1_500, c_zr=98_700, c_xf=200_000, d_xf=1_500, c_zf=98_700,
    l=0.210, d=0.266, a=0.383, b=0.574, n=0.489, r0_r=0.173, r0_f=0.085, h=0.087, f=0.137, d2=0.3, e=0.28, g=9.81,
    # MODEL.md §12: tyre damping (both models, the paper's tyres have none), the pitch model's k_s, k_u and seat
    d_zf=0, d_zr=0, k_s=0.30, k_u=0.30, user_x=0, user_z=0, m_u=0,
)


def test_defaults_are_model_md():
    P = Parameters()
    assert set(PARAMETER_NAMES) == set(MODEL_MD)
    for name, value in MODEL_MD.items():
        assert getattr(P, name) == value, name
    assert P.total_mass == 64.0
    assert list(P.array()) == [MODEL_MD[k] for k in PARAMETER_NAMES]
    assert P.as_dict() == {k: float(v) for k, v in MODEL_MD.items()}
    assert set(PARAMETER_INFO) == set(PARAMETER_NAMES)


def test_the_paper_model_lacks_the_pitch_parameters():
    assert set(MODEL_PARAMETERS["pitch"]) == set(PARAMETER_NAMES) and set(MODELS) == {"paper", "pitch"}
    assert set(PARAMETER_NAMES) - set(MODEL_PARAMETERS["paper"]) == {"k_s", "k_u", "user_x", "user_z", "m_u"}


def test_user_adds_eighty_kilograms():
    assert USER_MASS == 80.0
    assert Parameters().with_user().m_s == 130.0
    assert Parameters(m_s=60).with_user(10).m_s == 70.0


def test_record_is_immutable_and_replace_copies():
    P = Parameters()
    with pytest.raises(dataclasses.FrozenInstanceError):
        P.m_s = 60.0
    Q = P.replace(K_s=15_000)
    assert (P.K_s, Q.K_s) == (10_000.0, 15_000.0)
    assert isinstance(Q.K_s, float)


@pytest.mark.parametrize("name, value", [
    ("m_s", 0.0), ("m_s", -1.0), ("m_c", -0.1), ("m_ft", 0), ("m_rt", -8), ("theta_c", 0.0),
    ("K_s", 0.0), ("c_zf", -1.0), ("c_zr", 0.0), ("N_s", -1.0), ("d_xf", -0.5), ("c_xr", -1.0),
    ("m_s", math.nan), ("K_s", math.inf), ("a", -math.inf), ("g", math.nan), ("g", -9.81),
    ("m_s", "50"), ("K_s", None), ("m_rt", True), ("m_c", [2.0]),
])
def test_invalid_values_name_the_parameter(name, value):
    with pytest.raises(ParameterError) as err:
        Parameters(**{name: value})
    assert err.value.name == name
    assert name in str(err.value)
    with pytest.raises(ParameterError) as err:
        Parameters().replace(**{name: value})
    assert err.value.name == name


def test_zero_damping_and_slip_stiffness_are_allowed():
    P = Parameters(N_s=0, d_xf=0, d_xr=0, c_xf=0, c_xr=0, g=0)
    assert (P.N_s, P.c_xr, P.g) == (0.0, 0.0, 0.0)


def test_unknown_name_in_replace():
    with pytest.raises(ParameterError) as err:
        Parameters().replace(m_S=60.0)
    assert err.value.name == "m_S"
    with pytest.raises(TypeError):
        Parameters(m_S=60.0)


@pytest.mark.parametrize("overrides, name", [
    (dict(d=0.01), "d"),              # the arm is too short to reach the ground
    (dict(a=0.1, d=0.2), "d"),        # the joint sits too high: |r0_r - (b - a)| = 0.301 > d
    (dict(b=0.4, n=0.45), "n"),       # the front wheel centre below the road
])
def test_geometry_where_a_tyre_cannot_touch_the_ground(overrides, name):
    with pytest.raises(ParameterError) as err:
        Parameters(**overrides)
    assert err.value.name == name


def test_geometry_at_the_edge_is_accepted():
    P = Parameters()
    reach = abs(P.r0_r - (P.b - P.a))
    Parameters(d=reach * 1.001)
    with pytest.raises(ParameterError):
        Parameters(d=reach)


@pytest.mark.parametrize("name, value", [("c_zf", 1e300), ("m_s", 5e3), ("K_s", 2e8), ("N_s", 1e7), ("a", -6.0), ("g", 1e3)])
def test_absurd_magnitudes_are_refused_at_their_name(name, value):
    with pytest.raises(ParameterError, match=f"^{name}: must be at most"):
        Parameters().replace(**{name: value})
