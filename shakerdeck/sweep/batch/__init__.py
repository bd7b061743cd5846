"""Batch submission of sweep points: local pool, SLURM and PBS job arrays."""
