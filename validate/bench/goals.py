"""The benchmark's headline figures and their goals: one table, used by the printed lines and bench.json."""

from __future__ import annotations

from typing import Any

# headline figure -> (the benchmark's key under bench.json "details", the key in its result), in print order
FIGURES: dict[str, tuple[str, str]] = {
    "planner_batch_vs_loop": ("planner", "ratio"),
    "replay_vs_raw_step": ("replay", "ratio"),
    "sweep_points_per_s": ("sweep_10000", "points_per_s"),
    "peak_memory_mb": ("sweep_10000", "peak_tree_rss_mb"),
    "stride_s": ("stride", "stride_s"),
    "gait_search_s": ("gait_search", "gait_search_s"),
    "control_s": ("control", "control_s"),
    "design_points_per_s": ("design", "points_per_s"),
    "design_default_wall_s": ("design", "default_wall_s"),
}
# headline figure -> its goal (bench.json "goals")
GOALS: dict[str, str] = {"planner_batch_vs_loop": ">= 50", "replay_vs_raw_step": ">= 0.7", "peak_memory_mb": "< 2048",
                         "stride_s": "< 30", "gait_search_s": "< 600", "control_s": "< 300", "design_default_wall_s": "< 300"}


def goal(figure: str) -> str:
    """e.g. ``goal >= 50``, as the printed lines say it."""
    return f"goal {GOALS[figure]}"


def headline(details: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The headline figures out of the benchmarks' results (keyed as bench.json "details"; those run)."""
    return {name: details[bench][key] for name, (bench, key) in FIGURES.items() if bench in details}
