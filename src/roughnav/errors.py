"""Exceptions of roughnav, one hierarchy for the library and the command line.

* :class:`RoughnavError` is the base of everything roughnav raises on purpose.
* :class:`InputError` (also a :class:`ValueError`) is a mistake the user can
  fix: a problem file, an argument, a raster, a request that would not fit the
  memory or time budget. The command line answers it with exit 2 and one line.
* :class:`NoPathError` says that no plan exists for a valid request, and why
  (exit 1).
* :class:`EndpointError` is both: the start or the goal cannot be used (on a
  forbidden cell, or the chassis cannot stand there). No plan exists (exit 1,
  like every :class:`NoPathError`), and the start or the goal is what to change.

Anything else that escapes is a bug in roughnav (exit 3, "internal error").
"""

from __future__ import annotations

from typing import Any

__all__ = ["EndpointError", "InputError", "NoPathError", "RoughnavError"]


class RoughnavError(Exception):
    """Base class of the errors roughnav raises on purpose."""


class InputError(RoughnavError, ValueError):
    """Bad input the user can fix (problem file, argument, raster, budget refusal).

    Subclasses :class:`ValueError` so that callers catching ``ValueError`` keep
    working; the message names the file, key or argument and what was expected.
    """


class NoPathError(RoughnavError):
    """No plan exists for the request, with the reason why.

    Parameters
    ----------
    message : str
        Human-readable explanation.
    reason : str
        ``"blocked"`` (no route through traversable cells at all),
        ``"uncertainty"`` (routes exist but none meets the uncertainty
        bounds), ``"budget"`` (the search hit its label budget first), or
        ``"trajectory"`` (the trajectory planner could not follow a portion),
        or ``"localization"`` (no trajectory realizes an uncertainty within
        the bounds: the fixes the path counts on are not seen by the placed
        sensor, also after replanning).
    best_goal_uncertainty : float
        Lowest uncertainty radius [m] with which the search reached the goal
        (``inf`` when it never did within ``I_max``).
    expanded : int
        Number of search labels (or lattice states) expanded.
    wavefront : object, optional
        The path planner's :class:`~roughnav.planning.path.results.Wavefront`, for figures.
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
            (
                type(self),
                str(self),
                self.reason,
                self.best_goal_uncertainty,
                self.expanded,
                self.wavefront,
                self.portion,
            ),
        )


class EndpointError(NoPathError, InputError):
    """The start or the goal cannot be used: a :class:`NoPathError` and an :class:`InputError`.

    Raised by :func:`roughnav.planning.endpoints.validate_endpoints` with
    ``reason="blocked"`` (on a forbidden cell of the cost map) or
    ``reason="trajectory"`` (no valid placement of the chassis there).
    Parameters as in :class:`NoPathError`.
    """


def _rebuild(
    cls: type[NoPathError],
    message: str,
    reason: str,
    best: float,
    expanded: int,
    wavefront: Any,
    portion: int | None,
) -> NoPathError:
    return cls(
        message, reason=reason, best_goal_uncertainty=best, expanded=expanded, wavefront=wavefront, portion=portion
    )
