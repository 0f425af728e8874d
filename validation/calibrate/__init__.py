"""Calibration of an FEA case's pressure-elongation curve to a target (issue 11 part 2).

- :mod:`.target`: the target curve (the paper's law, zero offset, or measured rows).
- :mod:`.objective`: residuals and RMS of an FEA curve against the target.
- :mod:`.parameters`: the free parameters the calibration may fit, with their bounds.
- :mod:`.evaluate`: one FEA evaluation (case overrides -> mesh -> solve -> curve), logged.
- :mod:`.fit`: the seed sweep and the bounded ``scipy.optimize`` search.
- :mod:`.output`: the calibrated geometry TOML, case TOML, JSON and plot.
"""
