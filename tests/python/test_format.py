"""The one number format of the command line and the figures (lambdacirc._format.complex_text):
real-looking text for real values, both parts when either shows at the precision asked for
(relative to the modulus, not to 1), "i" / "-i" for unit coefficients, "0" for any zero, and
no "nan" from finite input."""

import cmath
import math

import numpy as np
import pytest

from lambdacirc._format import complex_text
from lambdacirc._parse import parse_complex


@pytest.mark.parametrize("z,text", [
    (0, "0"),
    (0.0, "0"),
    (-0.0, "0"),
    (complex(-0.0, -0.0), "0"),
    (complex(0.0, -0.0), "0"),
    (1, "1"),
    (-1, "-1"),
    (1j, "i"),
    (-1j, "-i"),
    (complex(-0.0, 1.0), "i"),
    (0.5, "0.5"),
    (2.5j, "2.5i"),
    (-2.5j, "-2.5i"),
    (0.5 + 1j, "0.5+i"),
    (2 - 1j, "2-i"),
    (-0.5 - 0.25j, "-0.5-0.25i"),
    (1 + 2j, "1+2i"),
    (complex(1.0, -0.0), "1"),
    (-1e-300, "-1e-300"),
    (1e308 + 1e308j, "1e+308+1e+308i"),
])
def test_exact_values(z, text):
    assert complex_text(z) == text


def test_tiny_parts_relative_to_the_modulus():
    # the spectrum's mode 4 at λ = 1: both parts ~1e-17, so both are shown
    z = 1.3877788e-17 + 8.2e-17j
    assert complex_text(z, 8) == "1.3877788e-17+8.2e-17i"
    # a rounding residue next to a unit part does not show at this precision
    assert complex_text(cmath.exp(1j * math.pi / 2)) == "i"  # 6.1e-17+1j
    assert complex_text(cmath.exp(1j * math.pi)) == "-1"  # -1+1.2e-16j
    assert complex_text(1 + 1e-17j) == "1"
    # a part just above 10^-digits of |z| shows; just below, it does not
    assert complex_text(1 + 2e-6j, 6) == "1+2e-06i"
    assert complex_text(1 + 5e-7j, 6) == "1"
    assert complex_text(1 + 5e-7j, 8) == "1+5e-07i"


def test_significant_digits():
    assert complex_text(math.pi, 4) == "3.142"
    assert complex_text(math.pi * (1 + 1j), 4) == "3.142+3.142i"
    assert complex_text(cmath.exp(1j * math.pi / 4) / 2, 4) == "0.3536+0.3536i"
    assert complex_text(123456789.0, 4) == "1.235e+08"


def test_subnormal_and_huge_values_never_give_nan():
    values = [5e-324, 5e-324j, 5e-324 + 5e-324j, 1e-320j, 1.7e308 + 1.7e308j, -1.7e308j,
              complex(1e308, 1e-308), complex(1e-308, -1e308)]
    rng = np.random.default_rng(0)
    values += list(rng.standard_normal(200) * 10.0 ** rng.integers(-300, 300, 200)
                   + 1j * rng.standard_normal(200) * 10.0 ** rng.integers(-300, 300, 200))
    for z in values:
        text = complex_text(z)
        assert "nan" not in text and "inf" not in text, (z, text)
    assert complex_text(1e-320j, 4) == "1e-320i"


def test_text_reads_back_as_the_number():
    """What is printed parses back (the CLI's parse_complex) to the value to its digits."""
    rng = np.random.default_rng(1)
    for z in list(rng.standard_normal(50) + 1j * rng.standard_normal(50)) + [1j, -1j, 0.5 - 1j]:
        back = parse_complex(complex_text(z, 12))
        assert abs(back - z) <= 1e-11 * abs(z), (z, complex_text(z, 12))


def test_non_finite_input_is_named():
    assert complex_text(float("nan")) == "nan"
    assert complex_text(float("inf")) == "inf"
    assert complex_text(complex(float("inf"), float("nan"))) == "inf+nani"
    assert complex_text(complex(1.0, -float("inf"))) == "1-infi"
