"""Developer tools run by make targets (fuzz, load, audit); not part of the installed package."""
