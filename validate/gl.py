"""MuJoCo's ``MUJOCO_GL`` (its rendering backend), read before mujoco is imported.

mujoco refuses to be imported at all when MUJOCO_GL names no backend it knows (a RuntimeError at
``import mujoco``), which would break every command, ``--help`` included, though none of them renders
with MuJoCo (figures are matplotlib's, the recording rerun's). So a value MuJoCo would refuse is taken
out of this process's environment before the import, with a note on stderr naming the variable, its
value and the backends allowed (a command that rendered with MuJoCo would refuse it instead, exit 2,
from :data:`REFUSED`).
"""

from __future__ import annotations

import os
import sys

BACKENDS = ("egl", "osmesa", "glfw")  # the headless (egl, osmesa) and windowed (glfw) backends on Linux
# What mujoco's gl_context accepts besides (on Linux): on/off switches and glx.
_ACCEPTED = BACKENDS + ("glx", "", "enable", "enabled", "on", "true", "1", "disable", "disabled", "off", "false", "0")
REFUSED: dict[str, str] = {}  # MUJOCO_GL's value when it was taken out ({"MUJOCO_GL": value})


def screen_environment() -> None:
    """Take a MUJOCO_GL that mujoco would refuse out of os.environ (once), saying so on stderr."""
    value = os.environ.get("MUJOCO_GL")
    if value is None or value.lower().strip() in _ACCEPTED:
        return
    REFUSED["MUJOCO_GL"] = value
    del os.environ["MUJOCO_GL"]
    print(f"note: MUJOCO_GL={value[:60]!r} is not a MuJoCo rendering backend (allowed: {', '.join(BACKENDS)}); "
          "ignored: this command does not render with MuJoCo", file=sys.stderr)
