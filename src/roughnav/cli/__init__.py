"""The ``roughnav`` command line: one module per command, each thin over the library.

:mod:`~roughnav.cli.app` holds the parser, the entry point :func:`main` and the
mapping of errors to exit codes; :mod:`~roughnav.cli.plan`,
:mod:`~roughnav.cli.check`, :mod:`~roughnav.cli.figures`,
:mod:`~roughnav.cli.demo` and :mod:`~roughnav.cli.simulate` one command each.
"""

from roughnav.cli.app import main

__all__ = ["main"]
