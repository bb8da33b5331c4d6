"""Subcommands of `itcm` that need the simulator (the `[sim]` extra)."""
