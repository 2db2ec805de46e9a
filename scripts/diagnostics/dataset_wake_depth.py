"""How deep the wakes in a wakesteer dataset are: per sample, the farm's mean ws_eff / ws.

Usage: .venv/bin/python scripts/diagnostics/dataset_wake_depth.py DATA_DIR [PARTS]
Reads the first PARTS part files (default 3) and prints the count and percentiles.
"""
import glob
import sys

import numpy as np
from safetensors.numpy import load_file

parts = sorted(glob.glob(f"{sys.argv[1]}/part-*.safetensors"))[: int(sys.argv[2]) if len(sys.argv) > 2 else 3]
depth = []
for path in parts:
    d = load_file(path)
    o = d["offsets"]
    depth += [d["ws_eff"][o[k] : o[k + 1]].mean() / d["ws"][k] for k in range(len(o) - 1)]
print(f"samples {len(depth)}; mean ws_eff/ws percentiles 1/10/50/90: "
      + " ".join(f"{v:.3f}" for v in np.percentile(depth, [1, 10, 50, 90])))
