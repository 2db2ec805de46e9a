"""IEA Wind Task 37's wind farm layout case study 1 with wakesteer: writes the case study's
16-, 36- and 64-turbine layouts (which ship inside PyWake's package) as wakesteer layout
files on config/turbines/iea37_335mw.yaml, and with --compare runs `wakesteer aep` on each
with the case study's wake model and wind rose, beside its reference AEPs, total and per
direction bin.

    scripts/iea37.py --out DIR [--compare] [--bin PATH]

The reference AEPs are the case study's own (its iea37-ex*.yaml files, computed by its
iea37-aepcalc.py), read from PyWake's copy of them; nothing here is copied into the project.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import yaml
from py_wake.examples.data.iea37 import iea37_path

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIZES = (16, 36, 64)
SITE = os.path.join(ROOT, "config", "sites", "iea37.yaml")


def case_study(n):
    """(x, y, reference AEP [MWh], reference AEP per direction bin [MWh]) of the n-turbine case."""
    with open(os.path.join(iea37_path, f"iea37-ex{n}.yaml")) as f:
        definitions = yaml.safe_load(f)["definitions"]
    position = definitions["position"]["items"]
    aep = definitions["plant_energy"]["properties"]["annual_energy_production"]
    return position["xc"], position["yc"], aep["default"], aep["binned"]


def write_layout(n, path):
    x, y, _, _ = case_study(n)
    layout = {"turbine": os.path.join(ROOT, "config", "turbines", "iea37_335mw.yaml"),
              "turbines": [{"id": f"T{i:02d}", "x": float(a), "y": float(b)} for i, (a, b) in enumerate(zip(x, y))]}
    with open(path, "w") as f:
        f.write(f"# IEA Wind Task 37 case study 1, {n} turbines (from PyWake's iea37-ex{n}.yaml)\n")
        yaml.safe_dump(layout, f, sort_keys=False)


def aep(binary, layout):
    """`wakesteer aep` with the case study's model: its deficit, no rotor averaging."""
    out = subprocess.run([binary, "aep", "--layout", layout, "--site", SITE, "--variant", "iea37",
                          "--rotor-average", "centre", "--json"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder for iea37_16.yaml, iea37_36.yaml, iea37_64.yaml")
    parser.add_argument("--compare", action="store_true", help="run wakesteer aep on each beside the reference")
    parser.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "wakesteer"))
    options = parser.parse_args()
    os.makedirs(options.out, exist_ok=True)
    worst = 0.0
    for n in SIZES:
        path = os.path.join(options.out, f"iea37_{n}.yaml")
        write_layout(n, path)
        if not options.compare:
            print(f"wrote {path}")
            continue
        _, _, total, binned = case_study(n)
        started = time.perf_counter()
        mine = aep(options.bin, path)
        seconds = time.perf_counter() - started
        got_total = mine["aep_gwh"] * 1e3
        bins = [abs(s["aep_gwh"] * 1e3 - b) / b for s, b in zip(mine["sectors"], binned)]
        rel = abs(got_total - total) / total
        worst = max(worst, rel, *bins)
        print(f"{n} turbines: {got_total:,.5f} MWh, reference {total:,.5f} MWh: {rel:.1e} relative; "
              f"worst of {len(bins)} direction bins {max(bins):.1e}; {seconds:.3f} s (the whole command)")
    if options.compare and worst > 1e-6:
        sys.exit(f"wakesteer and the case study's reference differ by {worst:.1e}")


if __name__ == "__main__":
    main()
