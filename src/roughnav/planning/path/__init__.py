"""Path planning (paper §3.2): the uncertainty-aware wavefront and the exact label search."""

from roughnav.planning.path.search import (
    Path,
    PathEvaluation,
    Portion,
    Wavefront,
    evaluate_path,
    plan_path,
    plan_wavefront,
    propagate,
)

__all__ = [
    "Path",
    "PathEvaluation",
    "Portion",
    "Wavefront",
    "evaluate_path",
    "plan_path",
    "plan_wavefront",
    "propagate",
]
