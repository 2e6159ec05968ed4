"""fibersim: single flexible fibers in viscous shear flow.

A fiber is a chain of rigid spheres joined by ball-and-socket joints with
bending and twisting stiffness (Skjetne, Ross & Klingenberg, J. Chem. Phys. 107,
2108, 1997). All quantities are dimensionless (docs/MODEL_CHOICES.md).

Public API::

    from fibersim import FiberParams, FlowParams, WallParams, ModelParams
    from fibersim import RunConfig, run, write_trajectory
    result = run(RunConfig(model=ModelParams(fiber=FiberParams(bending_stiffness=20)),
                           orbit_constant=0.5, periods=3))
    result.summary()   # the same keys as ``fibersim simulate --json``
"""

__version__ = "0.1.0"

from .h5md import read_trajectory, write_trajectory  # noqa: E402
from .model import FiberModel  # noqa: E402
from .params import FiberParams, FlowParams, ModelParams, WallParams  # noqa: E402
from .simulate import RunConfig, SimulationResult, UnstableError, run  # noqa: E402

__all__ = ["FiberModel", "FiberParams", "FlowParams", "ModelParams", "RunConfig",
           "SimulationResult", "UnstableError", "WallParams", "__version__",
           "read_trajectory", "run", "write_trajectory"]
