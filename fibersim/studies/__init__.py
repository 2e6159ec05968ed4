"""Studies built from many runs: the paper's reproductions, sweeps, plots, benchmarks."""
