"""Disparity maps: PFM files and the Middlebury evaluation."""
