"""Formulas of the paper's model: contact law, particle masses, restitution theory (cgs)."""
