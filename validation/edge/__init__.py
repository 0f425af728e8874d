"""The command line's shared edge: one TOML reader, one path checker, one error formatter,
one progress renderer and one result formatter, used by every ``validation/cli/<group>.py``.

The packages' cores never import from here (the map's arrows point into ``validation``).
"""
