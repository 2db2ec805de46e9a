"""A wakesteer dataset shard read by Python's `safetensors` (the README's snippet), and its
samples re-simulated by PyWake itself."""
import json
import subprocess

import numpy as np
from safetensors.numpy import load_file

from test_pywake_oracle import pywake


def test_shard_reads_in_python_and_matches_pywake(tmp_path, wakesteer):
    out = tmp_path / "data"
    subprocess.run([wakesteer, "datagen", "--kind", "enhanced", "--scenarios", "4", "--seed", "8",
                    "--max-turbines", "15", "--population", "10", "--generations", "4",
                    "--samples-per-scenario", "5", "--scenarios-per-file", "2", "-o", str(out)],
                   check=True, capture_output=True)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] and manifest["totals"]["samples"] == 20

    # The README's snippet:
    d = load_file(str(out / "part-00000.safetensors"))
    farm = slice(d["offsets"][0], d["offsets"][1])
    x, y, yaw, power = d["x"][farm], d["y"][farm], d["yaw"][farm], d["power"][farm]

    assert d["offsets"][-1] == len(d["x"]) == len(d["power"])
    np.testing.assert_allclose(
        [d["power"][a:b].sum() for a, b in zip(d["offsets"][:-1], d["offsets"][1:])], d["farm_power"], rtol=1e-12)
    assert set(d["split"]) <= {0, 1, 2} and set(d["style"]) <= {0, 1, 2, 3}
    wfm = pywake("niayifar", "gq4x4")
    for s in [0, 7]:
        a, b = d["offsets"][s], d["offsets"][s + 1]
        sim = wfm(d["x"][a:b], d["y"][a:b], wd=d["wd"][s], ws=d["ws"][s], TI=d["ti"][s],
                  yaw=d["yaw"][a:b], tilt=0)
        np.testing.assert_allclose(d["power"][a:b], sim.Power.values.ravel(), rtol=1e-7, atol=1e-3)
        np.testing.assert_allclose(d["ws_eff"][a:b], sim.WS_eff.values.ravel(), rtol=1e-7)
    assert len(x) == len(y) == len(yaw) == len(power) >= 2
