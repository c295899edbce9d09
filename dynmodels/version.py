"""The package's version, in a module of its own at the bottom of the layers: the command line's
``--version`` and a sweep's metadata read it here, and ``dynmodels.__version__`` re-exports it."""

__version__ = "0.1.0"  # as pyproject.toml's version
