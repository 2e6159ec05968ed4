"""The fiber model: geometry, ambient flows, the wall, elasticity, mobility, initial states.

Everything a right-hand side needs, in pure numpy (the reference path) and compiled
(``_kernels``, private, reached only through ``FiberModel``), plus Jeffery's
rigid-ellipsoid theory that stiff fibers follow.
"""

from fibersim.model.fiber import Configuration, FiberModel

__all__ = ["Configuration", "FiberModel"]
