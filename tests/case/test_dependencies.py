"""A case is data: loading one needs neither the analyses nor the compiled core."""

import subprocess
import sys


def test_loading_a_case_imports_no_analysis_or_core():
    code = ("import sys, fluidbed; fluidbed.Case.load('demo-2d'); "
            "print(sorted(m for m in sys.modules if m.startswith(('fluidbed.analysis', 'fluidbed._core'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_analysis_keeps_the_minimum_fluidization_velocity():
    from fluidbed.analysis import correlations
    from fluidbed.physics import correlations as physics

    assert correlations.minimum_fluidization_velocity is physics.minimum_fluidization_velocity
    assert correlations.LOOSE_PACKING_POROSITY == physics.LOOSE_PACKING_POROSITY
