"""``roughnav view DIR``: open the interactive viewer of a finished plan (``DIR/plan.html``) in the browser."""

from __future__ import annotations

import argparse
import webbrowser
from pathlib import Path as FsPath

from roughnav.cli._shared import EXIT_OK, Command, Progress
from roughnav.errors import InputError

__all__ = ["COMMAND", "arguments", "run"]

_DESCRIPTION = (
    "Open DIR/plan.html, the interactive 3-D viewer roughnav plan and roughnav demo write "
    "(terrain, visibility regions, path, trajectory; a slider along the trajectory), in the "
    "default web browser; prints the file's path when there is no browser to open it."
)

_EPILOG = """example:
  roughnav view results/two-landmarks
"""

#: ``roughnav view``: name, help line, description and epilog of the subcommand.
COMMAND = Command("view", "open the interactive viewer of a plan (plan.html)", _DESCRIPTION, _EPILOG)


def run(args: argparse.Namespace, progress: Progress) -> int:
    """Run ``roughnav view``: find ``plan.html``, open it in the browser or print its path."""
    target = FsPath(args.dir)
    page = target if target.suffix.lower() in (".html", ".htm") and not target.is_dir() else target / "plan.html"
    if not page.is_file():
        raise InputError(
            f"{page}: no plan.html (expected the output folder of roughnav plan or roughnav demo with figures; "
            "a plan without a trajectory has none, and --no-figures writes none: roughnav figures DIR draws it)"
        )
    uri = page.resolve().as_uri()
    if not args.no_browser and webbrowser.open(uri):
        print(f"roughnav view: opened {uri}")
    else:
        print(page.resolve())
    return EXIT_OK


def arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``roughnav view``."""
    p.add_argument("dir", metavar="DIR", help="output directory of roughnav plan (holding plan.html), or the file")
    p.add_argument("--no-browser", action="store_true", help="print the path of plan.html only")
