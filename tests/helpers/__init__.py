"""Shared test helpers: synthetic dumps, sweeps, an independent Python model of eqs. 1-4, plugin cases."""
