"""Move a model's wake-prior weights from its rotor-centre channels onto their rotor-averaged
copies, for the start of a fine-tuning run (stage 34 in the README).

Usage: .venv/bin/python scripts/diagnostics/prior_to_rotor.py FROM_DIR TO_DIR

A model grown into `prior_rotor_average` starts its rotor-averaged columns of
`wake_prior.weight` at zero, and 1,200 steps left them at a tenth of the rotor-centre ones:
the model kept reading the centre, which in the near wake is far deeper than the rotor's
mean. This writes W_rotor + W_centre to the rotor-averaged columns and zero to the centre
ones. Far from a turbine the two channels are nearly equal, so the model starts close to
what it computed; in the near wake it starts from the rotor average. config.json and
metrics.json are copied as they are.
"""
import json
import pathlib
import shutil
import sys

from safetensors.numpy import load_file, save_file


def main(source: pathlib.Path, target: pathlib.Path) -> None:
    config = json.loads((source / "config.json").read_text())
    cone = config["model"].get("wake_cone") or {}
    if not cone.get("prior_rotor_average"):
        sys.exit(f"{source}: its wake_cone has no prior_rotor_average, so no copies to move onto")
    tensors = load_file(str(source / "model.safetensors"))
    weight = tensors["wake_prior.weight"].copy()
    half = weight.shape[1] // 2
    if weight.shape[1] != 2 * half:
        sys.exit(f"{source}: wake_prior.weight has {weight.shape[1]} columns, not centre + rotor pairs")
    weight[:, half:] += weight[:, :half]
    weight[:, :half] = 0.0
    tensors["wake_prior.weight"] = weight
    target.mkdir(parents=True, exist_ok=True)
    save_file(tensors, str(target / "model.safetensors"))
    for name in ["config.json", "metrics.json"]:
        shutil.copy(source / name, target / name)
    moved = abs(weight[:, half:]).mean(axis=0)
    print(f"{target}: mean |w| of the rotor-averaged columns now {', '.join(f'{m:.4f}' for m in moved)}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]))
