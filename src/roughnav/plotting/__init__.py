"""Figures (PNG via matplotlib's Agg backend). Nothing else in roughnav imports this package.

One module per family of figures; this file re-exports them by name.
"""

import matplotlib

matplotlib.use("Agg")

__all__: list[str] = []
