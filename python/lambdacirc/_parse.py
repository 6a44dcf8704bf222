"""Text into numbers for the command line: complex numbers (bounded expressions such as
``exp(1j*pi/4)/2``), comma-separated first rows, and CSV files of positions.

Every function raises ValueError with a message naming the text; nothing is evaluated beyond
the arithmetic listed in :func:`parse_complex`, and no value leaves the double range.
"""

from __future__ import annotations

import ast
import cmath
import csv
import math
import operator
import re
import sys

import numpy as np

__all__ = ["MAX_NUMBER_CHARS", "parse_complex", "parse_row", "read_positions"]

_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNOPS = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_NAMES = {"pi": math.pi, "e": math.e, "i": 1j, "j": 1j}
_FUNCS = {"exp": cmath.exp, "sqrt": cmath.sqrt, "cos": cmath.cos, "sin": cmath.sin,
          "cis": lambda x: cmath.exp(1j * x), "polar": lambda r, t: r * cmath.exp(1j * t)}
# ln of the largest finite double (≈ 709.78): the bound of a power's log-magnitude (and of a
# trajectory's growth, in the CLI's overflow hint)
LOG_MAX = math.log(sys.float_info.max)
# The longest number text accepted: bounds the parse tree (and the evaluation's recursion).
MAX_NUMBER_CHARS = 1000


def _log_abs(z):
    """ln|z| without overflow in |z| (components up to the largest double); −inf for 0."""
    a, b = abs(z.real), abs(z.imag)
    hi, lo = max(a, b), min(a, b)
    if hi == 0:
        return -math.inf
    return math.log(hi) + 0.5 * math.log1p((lo / hi) ** 2)


def _bounded(v, text):
    """Every intermediate value must be a finite double, or an int within the double range:
    then each step is a float operation or a big-int one on at most 1024 bits, so no
    expression can run long or take memory (``9**9**9`` is refused, not computed)."""
    if isinstance(v, int):
        if abs(v) > sys.float_info.max:  # int–float comparison is exact in Python
            raise ValueError(f"{text!r} exceeds the double range (about 1.8e308)")
        return v
    c = complex(v)
    if not (math.isfinite(c.real) and math.isfinite(c.imag)):
        raise ValueError(f"{text!r} exceeds the double range (about 1.8e308)")
    return v


def _power(a, b, text):
    """``a ** b``, refused before it is computed when |a**b| = exp(Re b·ln|a| − Im b·arg a)
    exceeds the largest double (the magnitude comes from the operands alone)."""
    ca, cb = complex(a), complex(b)
    if ca != 0:
        log_mag = cb.real * _log_abs(ca) - cb.imag * cmath.phase(ca)
        if log_mag > LOG_MAX:
            raise ValueError(f"{text!r} exceeds the double range: a power has magnitude "
                             f"about e^{log_mag:.4g} (the largest double is e^{LOG_MAX:.5g})")
    return a ** b


def parse_complex(text):
    """Parse a complex number: ``1``, ``-0.5``, ``1+2j``, ``2i``, ``i``, ``exp(1j*pi/4)/2``,
    ``polar(0.5, pi/4)``. Only numbers, + − * / **, ``pi e i j`` and ``exp sqrt cos sin cis polar``
    are allowed. The result and every intermediate value must be finite doubles (powers are
    bounded from their operands before they are computed); the text has at most
    ``MAX_NUMBER_CHARS`` characters. Raises ValueError."""
    s = str(text).strip()
    if not s:
        raise ValueError("empty number")
    if len(s) > MAX_NUMBER_CHARS:
        raise ValueError(f"a number of {len(s)} characters (at most {MAX_NUMBER_CHARS})")
    try:
        val = complex(s.replace("i", "j").replace(" ", ""))
    except ValueError:
        val = None
    if val is None:
        src = s.replace("^", "**")
        # "2i" / "0.5i" -> "2j" for the expression parser
        src = re.sub(r"(?<![A-Za-z_])(\d+(?:\.\d*)?|\.\d+)i\b", r"\1j", src)
        try:
            tree = ast.parse(src, mode="eval")
        except (SyntaxError, RecursionError, MemoryError) as exc:
            raise ValueError(f"cannot parse {text!r} as a complex number") from exc

        def ev(node):
            if isinstance(node, ast.Expression):
                return ev(node.body)
            if (isinstance(node, ast.Constant) and isinstance(node.value, (int, float, complex))
                    and not isinstance(node.value, bool)):
                return _bounded(node.value, text)
            if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
                a, b = ev(node.left), ev(node.right)
                if isinstance(node.op, ast.Pow):
                    return _bounded(_power(a, b, text), text)
                return _bounded(_BINOPS[type(node.op)](a, b), text)
            if isinstance(node, ast.UnaryOp) and type(node.op) in _UNOPS:
                return _UNOPS[type(node.op)](ev(node.operand))
            if isinstance(node, ast.Name) and node.id in _NAMES:
                return _NAMES[node.id]
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in _FUNCS and not node.keywords):
                return _bounded(_FUNCS[node.func.id](*[ev(a) for a in node.args]), text)
            raise ValueError(f"cannot parse {text!r} as a complex number")

        try:
            val = complex(ev(tree))
        except OverflowError as exc:
            raise ValueError(f"{text!r} exceeds the double range (about 1.8e308)") from exc
        except (TypeError, ZeroDivisionError, RecursionError) as exc:
            raise ValueError(f"cannot parse {text!r} as a complex number: {exc}") from exc
    if not (math.isfinite(val.real) and math.isfinite(val.imag)):
        raise ValueError(f"{text!r} is not finite")
    return val


def parse_row(text):
    """Parse a comma-separated first row, e.g. ``"0.5,0.5,0,0"`` or ``"1+2j, 0, -1"``."""
    parts = [p for p in str(text).replace(";", ",").split(",")]
    if len(parts) < 1 or any(not p.strip() for p in parts):
        raise ValueError(f"{text!r}: expected comma-separated numbers")
    vals = []
    for k, p in enumerate(parts):
        try:
            vals.append(parse_complex(p))
        except ValueError as exc:
            raise ValueError(f"{text!r}: entry {k}: {exc}") from None
    return np.array(vals, dtype=complex)


def read_positions(path):
    """Read a CSV of positions with columns x,y (a header line is optional)."""
    xs = []
    with open(path, newline="") as fh:
        for i, row in enumerate(csv.reader(fh)):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) < 2:
                raise ValueError(f"{path}: line {i + 1}: expected two columns x,y")
            try:
                x, y = float(row[0]), float(row[1])
            except ValueError:
                if i == 0:  # header
                    continue
                raise ValueError(f"{path}: line {i + 1}: not numbers: {row}") from None
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError(f"{path}: line {i + 1}: not finite: {row}")
            xs.append(complex(x, y))
    if not xs:
        raise ValueError(f"{path}: no positions")
    return np.array(xs, dtype=complex)
