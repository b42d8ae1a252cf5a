"""Plain numpy source from a model declared through the Jourdain engine (as PyDy generates code).

`module_source(declaration)` writes the functions the simulators call, with common
subexpressions shared (sympy's cse) and M v' = q solved by an LDL^T factorisation that
skips M's structural zeros. The source uses only `np.cos`, `np.sin`, `np.sqrt`,
`np.maximum`, `positive` and arithmetic, so it runs on floats and numpy arrays, and numba
compiles it for the accurate simulator (scalars) and for the kernel's SIMD lanes, where
batch.py swaps `np` and `positive` for vectorisable twins. The source is generated once and
stored (`python -m wheelchair.codegen` rewrites it; a test holds the stored file equal to it).
"""
from __future__ import annotations

from pathlib import Path

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from . import pitch

GENERATED = "pitch_generated.py"


class _Printer(PythonCodePrinter):
    """Python expressions in `np.` functions; max(0, x) and the Heaviside step branch-free."""

    def _print_Max(self, expr):
        first, *rest = expr.args
        out = self._print(first)
        for arg in rest:
            out = f"np.maximum({out}, {self._print(arg)})"
        return out

    def _print_Heaviside(self, expr):
        return f"positive({self._print(expr.args[0])})"

    def _print_Pow(self, expr, rational=False):
        """A square as a product: numba's x**2 is a call with a loop, which keeps the kernel's lanes scalar."""
        base, exponent = expr.args
        if exponent == 2:
            text = self.parenthesize(base, 100)
            return f"({text} * {text})"
        return super()._print_Pow(expr, rational)

    def doprint(self, expr, assign_to=None):
        return super().doprint(expr, assign_to).replace("math.", "np.")


_PRINT = _Printer({"standard": "python3"}).doprint


def _unpack(names, vector, used) -> list[str]:
    return [f"    {name} = {vector}[{i}]" for i, name in enumerate(names) if sp.Symbol(name) in used]


def _body(expressions: dict[str, sp.Expr], prefix: str) -> tuple[list[str], list[str]]:
    """Assignments of the common subexpressions, then of each named expression."""
    replacements, reduced = sp.cse(list(expressions.values()), symbols=sp.numbered_symbols(prefix))
    lines = [f"    {sym} = {_PRINT(value)}" for sym, value in replacements]
    lines += [f"    {name} = {_PRINT(value)}" for name, value in zip(expressions, reduced)]
    return lines, list(expressions)


def _function(name: str, args: list[str], expressions: dict[str, sp.Expr], doc: str, returns: str | None = None
              ) -> list[str]:
    used = set().union(*(e.free_symbols for e in expressions.values()))
    lines, names = _body(expressions, "k")
    head = [f"def {name}({', '.join(args)}, p):", f'    """{doc}"""']
    result = returns or "(" + ", ".join(names) + ("," if len(names) == 1 else "") + ")"
    return head + _unpack(pitch.VECTOR_NAMES, "p", used) + lines + [f"    return {result}", "", ""]


def _ldl_solve(M: sp.Matrix, q: list[str], x: list[str]) -> list[str]:
    """Lines solving M x = q by LDL^T (M symmetric positive definite), skipping structural zeros.

    M's entries are the variables M_i_j (i <= j) and q's the names in `q`.
    """
    n = M.shape[0]
    nonzero = {(i, j) for i in range(n) for j in range(n) if M[min(i, j), max(i, j)] != 0}
    lines: list[str] = []
    L: set[tuple[int, int]] = set()  # (i, j), i > j: L_i_j is not structurally zero
    for j in range(n):
        terms = [f" - L_{j}_{k} * L_{j}_{k} * D_{k}" for k in range(j) if (j, k) in L]
        lines.append(f"    D_{j} = M_{j}_{j}" + "".join(terms))
        for i in range(j + 1, n):
            fill = [k for k in range(j) if (i, k) in L and (j, k) in L]
            if (j, i) in nonzero or fill:
                start = f"M_{j}_{i}" if (j, i) in nonzero else "0.0"
                terms = [f" - L_{i}_{k} * L_{j}_{k} * D_{k}" for k in fill]
                lines.append(f"    L_{i}_{j} = ({start}{''.join(terms)}) / D_{j}")
                L.add((i, j))
    for i in range(n):  # L w = q
        terms = [f" - L_{i}_{k} * w_{k}" for k in range(i) if (i, k) in L]
        lines.append(f"    w_{i} = {q[i]}" + "".join(terms))
    for i in reversed(range(n)):  # D L^T x = w
        terms = [f" - L_{k}_{i} * {x[k]}" for k in range(i + 1, n) if (k, i) in L]
        lines.append(f"    {x[i]} = w_{i} / D_{i}" + "".join(terms))
    return lines


def _response(decl: pitch.Declaration) -> list[str]:
    model = decl.model
    n = len(model.y)
    M = model.M
    entries = {f"M_{i}_{j}": M[i, j] for i in range(n) for j in range(i, n) if M[i, j] != 0}
    q_names = [f"q_{i}" for i in range(n)]
    expressions = entries | dict(zip(q_names, model.q)) | decl.outputs
    used = set().union(*(e.free_symbols for e in expressions.values()), decl.seat_acceleration.free_symbols)
    lines, _ = _body(expressions, "k")
    acc = [str(a) for a in decl.accelerations]
    seat, _ = _body({"seat_acc": decl.seat_acceleration}, "s")
    args = list(pitch.COORDINATES + pitch.SPEEDS + pitch.INPUTS)
    forces = "(F_zf, F_zr, F_xf, F_xr)"
    doc = ("Everything the equations of motion give at one state: q of M v' = q, v' = M^-1 q, the tyre "
           "loads, the spring length and tension, and the seat point's vertical acceleration.")
    return ([f"def response({', '.join(args)}, p):", f'    """{doc}"""']
            + _unpack(pitch.VECTOR_NAMES, "p", used) + lines + _ldl_solve(M, q_names, acc) + seat
            + [f"    return ({', '.join(q_names)}), ({', '.join(acc)}), {forces}, length, tension, seat_acc", "", ""])


def module_source() -> str:
    decl = pitch.declaration()
    k = decl.kinematics
    y, v = list(pitch.COORDINATES[:3]), list(pitch.SPEEDS[:3])
    header = [
        '"""The pitch model\'s equations, generated from its declaration (pitch.py) by codegen.py: do not edit.',
        "",
        "Regenerate with `python -m wheelchair.codegen` after a change to the declaration or the generator.",
        '"""',
        "# ruff: noqa: E741  (the paper's symbol l)",
        "import numpy as np",
        "",
        "",
        "def positive(x):",
        '    """1 where x > 0, else 0 (the Heaviside step, branch-free)."""',
        "    return (x > 0.0) * 1.0",
        "",
        "",
    ]
    functions = (
        _function("kinematics", y, {n: k[n] for n in ("wheelbase", "x_f", "x_r", "length", "seat_height")},
                  "The wheelbase FT_x - RT_x, the tyre centres' x, the spring length |r_DE| and the seat's height."),
        _function("wheelbase_rate", y + v, dict(decl.rates), "The rate of the wheelbase FT_x - RT_x.",
                  returns="wheelbase_rate"),
        _function("tyre_gaps", y + ["U_f", "U_r"], {"gap_f": k["gap_f"], "gap_r": k["gap_r"]},
                  "r0 - r_s of each tyre: > 0 while it touches the road."),
        _response(decl),
    )
    return "\n".join(header + [line for f in functions for line in f]).rstrip() + "\n"


def main() -> None:
    (Path(__file__).parent / GENERATED).write_text(module_source())


if __name__ == "__main__":
    main()
