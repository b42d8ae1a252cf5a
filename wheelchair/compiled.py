"""numba-compiled copies of model.py's closed-form equations, from the same source.

`model.py` is plain numpy so that it reads like the maths and works on arrays;
the integrators call these compiled twins. Each function is re-created with a
namespace in which its callees are the compiled versions, so one source of the
equations serves both the accurate and the batched simulator.
"""
import types

import numba

from . import model

_CLOSED_FORM = ("positive", "tyre_load", "spring_geometry", "loaded_radii", "tyre_forces", "mass_matrix", "response", "wheelbase")


def _compile_model() -> dict:
    namespace = dict(vars(model))
    for name in _CLOSED_FORM:
        source = getattr(model, name)
        python = types.FunctionType(source.__code__, namespace, name, source.__defaults__)
        namespace[name] = numba.njit(error_model="numpy", cache=True)(python)
    return namespace


_jit = _compile_model()
response = _jit["response"]
wheelbase = _jit["wheelbase"]
