"""The zero-return rule of Sec. 3.1: the s in (0.3, 0.9999) with phi(te) = 0 (leglab.stance.deflection.s_for_zero_return).

Expected values by derivation: with phi(t) = phi_m (sin(w t) - s sin(w t / s)), w = pi / Td (Eq. 9 from rest),
te = Td gives sin(pi) = 0, so phi(te) = 0 where sin(pi / s) = 0: s = 1/2, 1/3 in the interval; te = 2 Td gives
sin(2 pi / s) = 0: s = 2/3, 1/2, 2/5, 1/3. For a generic te the roots are checked on Eq. 9 itself
(deflection.deflection, not the rule's own expression).
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.stance import deflection


@pytest.mark.parametrize("ratio, expected", [(1.0, [1 / 3, 1 / 2]), (2.0, [1 / 3, 2 / 5, 1 / 2, 2 / 3])])
def test_roots_where_the_forcing_returns_to_zero(ratio, expected):
    td = 0.15
    assert deflection.s_for_zero_return(td, ratio * td) == pytest.approx(expected, abs=1e-10)


def test_generic_roots_zero_eq9_and_none_is_missed():
    td, te = 0.15, 0.2
    roots = deflection.s_for_zero_return(td, te)
    assert roots == sorted(roots) and all(0.3 < s < 0.9999 for s in roots)
    for s in roots:
        assert abs(float(deflection.deflection(te, 1.0, td, s))) < 1e-9
    # every sign change of phi(te) over a 40x finer scan of s is one of the roots (none missed, none extra)
    s = np.linspace(0.3, 0.9999, 160001)
    v = deflection.deflection(te, 1.0, td, s)
    changes = s[:-1][np.sign(v[:-1]) * np.sign(v[1:]) < 0]
    assert len(changes) == len(roots)
    np.testing.assert_allclose(changes, roots, atol=1e-5)
