"""stereoweigh host tools: calibration, parameter sets, service, diagnostics, simulation."""

__version__ = "0.1.0"
