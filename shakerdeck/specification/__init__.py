"""The spec: schema (every field, unit, default, check) and the quantities derived from it (cgs)."""
