"""Science on trajectories: orbit observables and the classes of motion (numpy only).

Nothing here runs a simulation (the import contract in pyproject.toml forbids it):
these are functions of bead positions, crossing times and rock angles.
"""
