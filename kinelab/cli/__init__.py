"""The ``kinelab`` command line (argparse only; the work is done by the library).

:mod:`~kinelab.cli.main` holds the parser and ``info``/``formats``; ``segment``,
``animate`` and ``batch`` each have their module with a ``register(sub)``.
"""

from kinelab.cli.main import EXIT_INTERNAL, EXIT_USAGE, build_parser, describe, main

__all__ = ["main", "build_parser", "describe", "EXIT_USAGE", "EXIT_INTERNAL"]
