"""Calibration: fit model inputs to a measured opening (a force trace, or one peak).

- :mod:`.trace`: read a measured force trace from CSV, checked.
- :mod:`.fit`: the bounded, scaled least-squares fits and their standard errors.
- :mod:`.calibrate_opening`: the ``calibrate_opening`` command.
"""
