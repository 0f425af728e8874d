"""Example inputs of the rig commands (data files only; see README.md here)."""
