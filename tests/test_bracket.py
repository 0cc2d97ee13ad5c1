"""Brent's method in plain Python (flexexu.reference.bracket) against SciPy's brentq, known
roots, and its errors; the clamped-mass roots need no scipy import."""

import math
import subprocess
import sys

import pytest
from scipy.optimize import brentq

from flexexu.errors import InputError, SolverError
from flexexu.reference.bracket import brent_root

CASES = [
    (lambda x: math.cos(x) - x, 0.0, 1.0),
    (lambda x: x**3 - 2.0 * x - 5.0, 2.0, 3.0),             # Wallis' cubic
    (lambda x: math.cos(x) * math.cosh(x) + 1.0, 1.0, 3.0),   # clamped-free beta_1 L
    (lambda x: (x - 1.0) ** 5, 0.0, 3.0),                     # a quintuple root (bisection)
    (lambda x: math.exp(x) - 1e-8, -30.0, 5.0),
    (lambda x: math.tanh(50.0 * (x - 0.3)), -1.0, 1.0),
]


@pytest.mark.parametrize("f, a, b", CASES)
@pytest.mark.parametrize("xtol", [1e-15, 1e-12, 1e-6])
def test_same_root_as_scipy_brentq(f, a, b, xtol):
    # the same step rules as SciPy's C brentq: the same root to within the requested tolerance
    # (in practice bit for bit)
    ours = brent_root(f, a, b, xtol=xtol, rtol=4 * 2.220446049250313e-16, maxiter=500)
    ref = brentq(f, a, b, xtol=xtol, rtol=4 * 2.220446049250313e-16, maxiter=500)
    assert abs(ours - ref) <= xtol + 1e-15 * abs(ref)


def test_known_roots():
    # Dottie number cos x = x and the clamped-free root 1.8751040687119611 (Blevins 1979)
    assert brent_root(lambda x: math.cos(x) - x, 0.0, 1.0, xtol=1e-15) == pytest.approx(
        0.7390851332151607, abs=2e-16)
    assert brent_root(CASES[2][0], 1.0, 3.0, xtol=1e-15) == pytest.approx(1.8751040687119611,
                                                                        abs=1e-15)


def test_end_point_root_and_errors():
    assert brent_root(lambda x: x - 2.0, 2.0, 5.0) == 2.0
    with pytest.raises(InputError, match="differ in sign"):
        brent_root(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(SolverError, match="did not converge in 3"):
        brent_root(lambda x: (x - 1.0) ** 5, 0.0, 3.0, xtol=1e-15, maxiter=3)


def test_clamped_mass_roots_import_no_scipy():
    # tip mass = beam mass, no rotary inertia: 1 + cos b cosh b + b (cos b sinh b - sin b cosh b)
    # = 0, solved here with SciPy (1.24792); the library's roots import no scipy at all
    ref = brentq(lambda b: 1 + math.cos(b) * math.cosh(b)
                 + b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b)), 1.0, 1.6,
                 xtol=1e-15)
    code = ("import sys\nfrom flexexu.beam import BeamProperties, TipBody\n"
            "from flexexu.reference.amm import ClampedMassModes\n"
            "m = ClampedMassModes(BeamProperties(1.0, 1.0, 1.0), TipBody(1.0), 3)\n"
            f"assert abs(m.beta[0] - {ref!r}) < 1e-12, m.beta\n"
            "print(sorted(k for k in sys.modules if k.split('.')[0] == 'scipy'))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
