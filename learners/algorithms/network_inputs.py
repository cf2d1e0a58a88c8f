"""The network's inputs as the paper defines them (section 2.1), shared by the network (learners/algorithms/mlp.py), its
numba kernels (learners/algorithms/mlp_kernels.py) and its file format (learners/algorithms/network_file.py)."""

HEADING_SCALE_DEG = 180.0
"""x1 = |heading_diff| / 180: heading differences never exceed 180 degrees (section 2.1)."""
