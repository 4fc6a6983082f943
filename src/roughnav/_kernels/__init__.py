"""Compiled helpers shared by the stages: one of each, numba ``njit(cache=True)``.

* :mod:`~roughnav._kernels.heap`: growable arrays (:func:`grow`) and the binary
  min-heap over a keys and a values array (:func:`heap_push`, :func:`heap_pop`);
* :mod:`~roughnav._kernels.grid`: the 8-neighbour table with its step lengths,
  world -> cell (:func:`cell_of`, the rule of ``Terrain.nearest_cell``) and the
  bilinear surface (:func:`bilinear`, the rule of ``Terrain.height``);
* :mod:`~roughnav._kernels.angles`: the angle wrap to [-π, π) (:func:`wrap`).

Kernels import the functions from their module (this package re-exports
nothing). numba keys a kernel's cache on the kernel's own file: after a change
here, delete the ``__pycache__`` folders of the kernels that call it.
"""

__all__: list[str] = []
