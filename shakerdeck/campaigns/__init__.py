"""Sweeps (many specs) and their batch submission (local, SLURM, PBS)."""
