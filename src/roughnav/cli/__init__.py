"""The ``roughnav`` command line: one module per command, each thin over the library."""

from roughnav.cli.app import main

__all__ = ["main"]
