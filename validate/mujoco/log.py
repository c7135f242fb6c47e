"""MuJoCo's warnings go to stderr, never to ``MUJOCO_LOG.TXT`` in the working folder.

MuJoCo's default warning handler prints and appends to ``MUJOCO_LOG.TXT`` in the current folder;
a user handler (``mujoco.set_mju_user_warning``, MuJoCo 4.0.1) replaces both. Divergences are
detected and reported by the replays themselves (validate/mujoco/replay.py, validate/mujoco/batch_replay.py).
"""

from __future__ import annotations

import sys

_INSTALLED = False


def _warn(message: str) -> None:
    print(f"MuJoCo warning: {message.strip()}", file=sys.stderr, flush=True)


def install() -> None:
    """Route MuJoCo's warnings to stderr in this process (idempotent)."""
    global _INSTALLED
    if not _INSTALLED:
        import mujoco

        mujoco.set_mju_user_warning(_warn)
        _INSTALLED = True
