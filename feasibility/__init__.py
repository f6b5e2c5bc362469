"""Feasibility analysis of prescribed-time control of Euler-Lagrange systems
under state, input and temporal (SIT) constraints."""

__version__ = "0.1.0"
