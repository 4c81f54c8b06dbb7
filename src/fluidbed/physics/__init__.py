"""Physical laws shared by the case (derived defaults) and the analyses (reference values).

Plain functions of numbers, no state: ``correlations`` holds the minimum fluidization velocity
(Eq. 22). The case package derives the inlet velocity from it, and the analysis package compares
runs with it, so it sits below both.
"""
