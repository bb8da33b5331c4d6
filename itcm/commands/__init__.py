"""Subcommands of `itcm` that need only the model (no simulator)."""
