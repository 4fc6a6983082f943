"""The one landmark -> colour mapping of every figure (and of the viewer).

A landmark's colour is fixed by its index in the problem's landmark list
(``problem.landmarks``, the order of the visibility regions), never by the
order in which a figure happens to meet it, so that a landmark has the same
colour in ``path.png``, ``visibility.png``, ``trajectory.png``,
``path_uncertainty.png``, the wavefront, placement and simulation figures.
The palette avoids the blue and red of the simulation's successful and
failed runs in its first six colours.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

__all__ = [
    "DEAD_RECKONING_COLOUR",
    "LANDMARK_COLOURS",
    "landmark_colour",
    "landmark_colours",
    "landmark_names",
    "portion_landmark",
]

#: One colour per landmark, by the landmark's index in the problem (cycled).
LANDMARK_COLOURS = ("#ff7f0e", "#9467bd", "#17becf", "#e377c2", "#bcbd22", "#8c564b", "#1f77b4", "#d62728")
#: Colour of what no landmark localizes (dead-reckoning portions, untracked configurations).
DEAD_RECKONING_COLOUR = "#262626"


def landmark_names(landmarks: Iterable[Any]) -> list[str]:
    """The names of landmarks (or of visibility regions' landmarks) in their order; ``"L<k>"`` when unnamed.

    Parameters
    ----------
    landmarks : iterable of Landmark or VisibilityRegion
        The problem's landmarks, or its visibility regions (their ``landmark``).

    Returns
    -------
    list of str
        One name per item, 1-based ``"L<k>"`` for an item without a name.
    """
    names = []
    for k, item in enumerate(landmarks):
        lm = getattr(item, "landmark", item)
        names.append(str(getattr(lm, "name", "") or f"L{k + 1}"))
    return names


def landmark_colours(names: Sequence[str]) -> dict[str, str]:
    """The colour of every landmark, by its index in ``names`` (the problem's landmark order).

    Parameters
    ----------
    names : sequence of str
        The problem's landmark names, in the problem's order (see :func:`landmark_names`).

    Returns
    -------
    dict of str to str
        Landmark name -> colour (``"#rrggbb"``); the palette cycles after
        ``len(LANDMARK_COLOURS)`` landmarks.

    Examples
    --------
    >>> landmark_colours(["mast", "cairn"])
    {'mast': '#ff7f0e', 'cairn': '#9467bd'}
    """
    colours: dict[str, str] = {}
    for k, name in enumerate(names):
        colours.setdefault(str(name), LANDMARK_COLOURS[k % len(LANDMARK_COLOURS)])
    return colours


def portion_landmark(colours: dict[str, str], landmarks: Iterable[str]) -> str | None:
    """The landmark whose colour a set of landmarks localizing together takes: the first in the problem's order.

    Parameters
    ----------
    colours : dict of str to str
        From :func:`landmark_colours` (its order is the problem's).
    landmarks : iterable of str
        Names of the landmarks seen together (e.g. a path portion's).

    Returns
    -------
    str or None
        The set's landmark earliest in ``colours``; None for an empty set or unknown names.
    """
    order = {n: k for k, n in enumerate(colours)}
    known = [n for n in landmarks if n in order]
    return min(known, key=order.__getitem__) if known else None


def landmark_colour(colours: dict[str, str], landmarks: Iterable[str]) -> str:
    """The colour of a set of landmarks localizing together (:func:`portion_landmark`'s).

    Parameters
    ----------
    colours : dict of str to str
        From :func:`landmark_colours`.
    landmarks : iterable of str
        Names of the landmarks seen together.

    Returns
    -------
    str
        :data:`DEAD_RECKONING_COLOUR` for an empty set or unknown names.
    """
    name = portion_landmark(colours, landmarks)
    return colours[name] if name is not None else DEAD_RECKONING_COLOUR
