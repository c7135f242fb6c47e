"""Two properties of the parameter set, each against its stated rule.

- The fewest samples of a stance: Eq. 9's motion has angular frequencies w = pi / Td (the excitation) and
  w0 = w / s (the spring's), and a sinusoid sampled every h shows its peak to 1 - cos(w h / 2) ~ (w h)^2 / 8,
  under 1e-3 for w h <= 0.089 (1 - cos(0.0445) = 9.9e-4, computed here). So n samples over [0, te] suffice
  when te / (n - 1) * max(w, w0) <= that bound, and n - 1 do not.
- A parameter set is immutable (it is shared by caches and copied into outputs): assigning to it fails.

Expected values: those rules (Eq. 9's frequencies typed from the paper's form, the 1e-3 bound from the cosine).
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from leglab.model import params
from leglab.model.params import default_params


@pytest.mark.parametrize("te, Td, s", [(0.2, 0.14, 0.947), (0.2, 0.14, 2.0), (1.0, 0.05, 0.5), (0.3, 0.2, 1.0)])
def test_min_samples_is_the_fewest_that_show_every_peak(te, Td, s):
    w_fast = max(math.pi / Td, math.pi / Td / s)
    bound = 0.089
    assert 1 - math.cos(bound / 2) <= 1e-3  # the bound keeps a peak within 1e-3
    n = params.min_samples({"te": te, "Td": Td, "s": s})
    assert te / (n - 1) * w_fast <= bound * (1 + 1e-12)
    assert te / (n - 2) * w_fast > bound


def test_a_parameter_set_cannot_be_changed_in_place():
    p = default_params()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.leg = p.spring
