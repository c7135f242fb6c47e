"""Each segment's inertia about its COM is at most m_i l_i^2 (a radius of gyration longer than the link is
not a link): just above that bound is refused, naming the key and the bound; at it, accepted.

Expected: the bound m_i l_i^2 computed here from Table I's masses and lengths in the defaults.
"""

from __future__ import annotations

import pytest

from leglab.errors import ConfigError
from leglab.model.params import default_params


@pytest.mark.parametrize("i", [1, 2, 3])
def test_inertia_above_m_l_squared_is_refused(i):
    leg = default_params().leg
    bound = getattr(leg, f"m{i}") * getattr(leg, f"l{i}") ** 2
    with pytest.raises(ConfigError, match=rf"leg\.J{i} = .*allowed: 0 <= J{i} <= m{i} l{i}\^2"):
        default_params().replace(leg={f"J{i}": bound * 1.001})
    assert getattr(default_params().replace(leg={f"J{i}": bound}).leg, f"J{i}") == bound
