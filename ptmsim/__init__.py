"""ptmsim: the command line. Argument parsing, progress and exit codes only."""

__version__ = "0.1.0"
