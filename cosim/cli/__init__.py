"""The command line: ``python -m cosim COMMAND ...``; parses, calls the library, writes files."""

from cosim.cli.main import main

__all__ = ["main"]
