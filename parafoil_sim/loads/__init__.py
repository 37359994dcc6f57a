"""Design loads: the maximum opening force when the inputs scatter (Monte Carlo).

- :mod:`.config`: the varied inputs' distributions, read from YAML and checked against the
  inputs' bounds.
- :mod:`.statistics`: percentiles with exact bootstrap intervals, the 95/95 tolerance bound
  by order statistics, the exceedance probability with a Clopper-Pearson interval.
- :mod:`.design_loads`: the ``design_loads`` command.
"""
