"""leglab: the analytic side of the leg-model cross-validation (the paper's Eq. 1-11).

Pure numpy/scipy; never imports mujoco. See README.md and docs/design.md.
"""

from leglab.errors import ConfigError, LeglabError, PlanError, SimulationError
from leglab.model.params import Params, default_params, load_params
from leglab.stance.planner import Stance, plan_stance

__all__ = ["ConfigError", "LeglabError", "PlanError", "SimulationError", "Params", "default_params",
           "load_params", "Stance", "plan_stance"]
