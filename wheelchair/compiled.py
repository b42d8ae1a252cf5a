"""numba-compiled copies of the closed-form equations, from the same source.

`model.py` (the paper model) and `pitch_generated.py` (the pitch model, generated from its
declaration) are plain numpy so that they work on arrays; the integrators call these compiled
twins. Each function is re-created with a namespace in which its callees are the compiled
versions, so one source of the equations serves both the accurate and the batched simulator.
"""
import types

import numba

from . import model, pitch_generated

_CLOSED_FORM = ("positive", "tyre_load", "spring_geometry", "loaded_radii", "tyre_forces", "mass_matrix", "response",
                "wheelbase")
PITCH_FUNCTIONS = ("positive", "kinematics", "wheelbase_rate", "tyre_gaps", "response")


def compile_module(module, names) -> dict:
    namespace = dict(vars(module))
    for name in names:
        source = getattr(module, name)
        python = types.FunctionType(source.__code__, namespace, name, source.__defaults__)
        namespace[name] = numba.njit(error_model="numpy", cache=True)(python)
    return namespace


_jit = compile_module(model, _CLOSED_FORM)
response = _jit["response"]
wheelbase = _jit["wheelbase"]
_pitch = compile_module(pitch_generated, PITCH_FUNCTIONS)
pitch_response, pitch_kinematics = _pitch["response"], _pitch["kinematics"]
pitch_wheelbase_rate, pitch_tyre_gaps = _pitch["wheelbase_rate"], _pitch["tyre_gaps"]
