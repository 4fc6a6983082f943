"""Path planning (paper §3): the uncertainty-aware wavefront and the exact label search.

Modules, in the order of the data:

* :mod:`~roughnav.planning.path.results`: what planning returns (Path, Portion,
  Wavefront, PathEvaluation, FailureReason);
* :mod:`~roughnav.planning.path.model`: the step model as the kernels read it
  (StepModel, the dilated cost layers, the localization factor);
* :mod:`~roughnav.planning.path.wavefront`: the label search of both modes;
* :mod:`~roughnav.planning.path.dijkstra`: one-label Dijkstra runs (the search
  without landmarks, the reverse cost-to-go);
* :mod:`~roughnav.planning.path.bounds`: what the exact search derives first
  (A* heuristic, branch-and-bound bounds, feasibility, first incumbent);
* :mod:`~roughnav.planning.path.evaluate`: the step model along a given path;
* :mod:`~roughnav.planning.path.api`: propagate, plan_wavefront, plan_path.
"""

from roughnav.planning.path.api import no_path_error, plan_path, plan_wavefront, propagate
from roughnav.planning.path.evaluate import evaluate_path
from roughnav.planning.path.results import FailureReason, Path, PathEvaluation, Portion, Wavefront

__all__ = [
    "FailureReason",
    "Path",
    "PathEvaluation",
    "Portion",
    "Wavefront",
    "evaluate_path",
    "no_path_error",
    "plan_path",
    "plan_wavefront",
    "propagate",
]
