"""The paper's study end to end (demo, reproduction)."""
