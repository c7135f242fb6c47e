"""The closed-form passive-ankle rows equal row 3 of the full generalized forces."""

import numpy as np
import pytest

from leglab.errors import ConfigError
from leglab.model.formulation import generalized_forces, row3
from leglab.model.params import default_params


@pytest.mark.parametrize("formulation", ["consistent", "printed"])
@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_row3_equals_full_row(formulation, law):
    # Independent route: the full 3-row generalized forces (checked against sympy elsewhere).
    p = default_params().replace(spring={"law": law})
    rng = np.random.default_rng(1)
    q, qd, qdd = rng.normal(size=(3, 3, 40))
    k = rng.uniform(1e4, 4e4, 40)
    full = generalized_forces(formulation, p, q, qd, qdd, k)[2]
    assert np.allclose(row3(formulation, p, q, qd, qdd, k), full, rtol=1e-12, atol=1e-12)


def test_unknown_formulation():
    with pytest.raises(ConfigError, match=r"formulation = 'x': unknown option; allowed: consistent, printed"):
        row3("x", default_params(), np.zeros(3), np.zeros(3), np.zeros(3), 0.0)
