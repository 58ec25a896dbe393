"""Loads components (in-process or FMU), assembles them at their UCIs, solves, sweeps; owns the CLI."""
