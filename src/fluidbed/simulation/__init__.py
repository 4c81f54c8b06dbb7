"""Simulation: composes the core solver, outputs and hooks, and runs the time loop."""

from .hooks import Hook
from .particles import ParticleArrays
from .simulation import Simulation, contact_duration

__all__ = ["Hook", "ParticleArrays", "Simulation", "contact_duration"]
