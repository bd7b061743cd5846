"""Sub-commands; each module defines ``register(subparsers)``."""
