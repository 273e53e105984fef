"""Run the command line: ``python -m locoman.cli``."""

from locoman.cli import console_main

console_main()
