"""benchmarks/profile_run.py runs on the package as laid out (it broke silently once)."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "profile_run.py"


@pytest.mark.slow  # ~6 s: a profiled run in a child process
def test_profile_script_splits_a_run():
    run = subprocess.run([sys.executable, str(SCRIPT), "--N", "6", "--S0", "650", "--t-end", "300",
                          "--reps", "1"], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    m = re.search(r"package: wall ([\d.]+) s .*?RHS (\d+)%, rest of integrator (-?\d+)%, "
                  r"outside the integrator (-?\d+)%", run.stdout)
    assert m, run.stdout
    shares = [int(g) for g in m.groups()[1:]]
    assert float(m.group(1)) > 0 and sum(shares) in range(98, 103)  # the three parts make the whole
    assert shares[0] > 0 and shares[2] >= 0
