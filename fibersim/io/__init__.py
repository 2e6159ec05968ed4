"""Input and output: atomic writes, H5MD trajectories, XYZ/CSV export."""
