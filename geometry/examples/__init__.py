"""Example geometry configurations (TOML), shipped as package data."""
