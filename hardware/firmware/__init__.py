"""Device-side firmware logic, written in the subset of Python that MicroPython runs.

No numpy, dataclasses or ``typing`` at runtime; hardware access only through the HAL
(``hal.py``). ``main.py`` is the entry point copied onto a board. This ``__init__`` imports
nothing so that it loads on a board too.
"""
