"""fluidbed: Euler-Lagrange (CFD-DEM) simulation of gas-solid fluidized beds."""

__version__ = "0.1.0"
