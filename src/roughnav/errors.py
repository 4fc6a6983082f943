"""Exceptions shared by the planning stages.

:class:`NoPathError` is raised by the path planner (the wavefront finds no
path within the uncertainty bounds) and by the trajectory planner (a portion
of the path cannot be followed by the chassis).
"""

from __future__ import annotations

from typing import Any

__all__ = ["NoPathError"]


class NoPathError(Exception):
    """No plan exists for the request, with the reason why.

    Parameters
    ----------
    message : str
        Human-readable explanation.
    reason : str
        ``"blocked"`` (no route through traversable cells at all),
        ``"uncertainty"`` (routes exist but none meets the uncertainty
        bounds), ``"budget"`` (the search hit its label budget first), or
        ``"trajectory"`` (the trajectory planner could not follow a portion).
    best_goal_uncertainty : float
        Lowest uncertainty radius [m] with which the search reached the goal
        (``inf`` when it never did within ``I_max``).
    expanded : int
        Number of search labels (or lattice states) expanded.
    wavefront : object, optional
        The path planner's :class:`~roughnav.pathplan.Wavefront`, for figures.
    portion : int, optional
        Index of the path portion that failed (trajectory planner).
    """

    def __init__(
        self,
        message: str,
        *,
        reason: str,
        best_goal_uncertainty: float = float("inf"),
        expanded: int = 0,
        wavefront: Any = None,
        portion: int | None = None,
    ) -> None:
        super().__init__(message)
        self.reason = reason
        self.best_goal_uncertainty = float(best_goal_uncertainty)
        self.expanded = int(expanded)
        self.wavefront = wavefront
        self.portion = portion

    def __reduce__(self) -> tuple[Any, ...]:
        # keep the keyword-only attributes through pickling (multiprocessing, Dask)
        return (
            _rebuild,
            (str(self), self.reason, self.best_goal_uncertainty, self.expanded, self.wavefront, self.portion),
        )


def _rebuild(message: str, reason: str, best: float, expanded: int, wavefront: Any, portion: int | None) -> NoPathError:
    return NoPathError(
        message, reason=reason, best_goal_uncertainty=best, expanded=expanded, wavefront=wavefront, portion=portion
    )
