"""The built-in scenario TOML files, installed as the package `itcm.scenarios`."""
