"""Sub-commands of the ``netfem`` CLI; each module defines ``register(subparsers)``."""
