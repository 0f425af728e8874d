"""The rig's wire protocol (see ``hardware/PROTOCOL.md``).

``crc``, ``framing`` and ``wire`` are written in the subset of Python that MicroPython runs
(no dataclasses, no ``typing``, only ``struct``), so the firmware imports the very same code
as the host. ``messages`` adds typed dataclasses on top for the host side (CPython only).
This ``__init__`` deliberately imports nothing, so that it also loads on a board.
"""
