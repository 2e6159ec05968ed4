"""Run control: a run's configuration, the guarded stepper, the method choice, ``run()``.

``run(config)`` integrates one fiber and returns a ``SimulationResult``; the web app
drives the same ``Stepper`` frame by frame.
"""

from fibersim.simulate.runner import (
    RunConfig,
    SimulationResult,
    Stepper,
    UnstableError,
    choose_method,
    frame_arrays,
    run,
)

__all__ = ["RunConfig", "SimulationResult", "Stepper", "UnstableError", "choose_method",
           "frame_arrays", "run"]
