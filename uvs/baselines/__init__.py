"""The CALIBRATED baseline: classical IBVS with the true intrinsics and depths."""
