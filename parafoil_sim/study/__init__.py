"""The Sobol study of the maximum opening force (the paper's Section 3), without ROS.

- :mod:`.study_config`: the study's inputs and bounds from YAML, checked against the model.
- :mod:`.estimators`: SALib's Sobol sampling and analysis, and the paper's Eqs. 18 to 21, on
  any vectorised model ``(N, D) -> N``.
- :mod:`.plots`: ``indices.png`` (Fig. 11) and ``convergence.png`` (Fig. 10).
- :mod:`.sobol_study`: the ``sobol_study`` command line.
"""
