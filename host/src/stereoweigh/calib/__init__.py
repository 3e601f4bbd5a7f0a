"""Stereo calibration: boards, detection, calibration with outlier rejection, checks, report."""
