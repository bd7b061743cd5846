"""Dumps -> cycle-averaged fields -> roll patterns and plots."""
