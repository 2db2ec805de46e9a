"""Average the weights of surrogate models of one architecture (a "model soup", Wortsman et
al. 2022): the shipped stage 41 and the README's probes. Models fine-tuned from one another lie
in one basin, where the average of their weights is itself a model.

Usage: .venv/bin/python scripts/average_weights.py OUT_DIR MODEL_DIR MODEL_DIR...

The models' config.json must agree (architecture and normalisation: the average is only
meaningful for one feature scaling), and so must their tensors' names and shapes. OUT_DIR
gets the averaged model.safetensors, the first model's config.json and metrics.json, and
soup.json naming the models averaged.
"""
import json
import pathlib
import shutil
import sys

import numpy as np
from safetensors.numpy import load_file, save_file


def main(target: pathlib.Path, sources: list[pathlib.Path]) -> None:
    if len(sources) < 2:
        sys.exit("name at least two models to average")
    configs = [json.loads((s / "config.json").read_text()) for s in sources]
    for source, config in zip(sources[1:], configs[1:]):
        differ = sorted(k for k in set(config) | set(configs[0]) if config.get(k) != configs[0].get(k))
        if differ:
            sys.exit(f"{source}/config.json differs from {sources[0]}'s in {', '.join(differ)}")
    weights = [load_file(str(s / "model.safetensors")) for s in sources]
    for source, tensors in zip(sources[1:], weights[1:]):
        unshared = sorted(set(tensors) ^ set(weights[0]))
        if unshared:
            sys.exit(f"{source}: tensors {', '.join(unshared)} are in only one of it and {sources[0]}")
        for name, tensor in tensors.items():
            if tensor.shape != weights[0][name].shape:
                sys.exit(
                    f"{source}: tensor {name} is {tensor.shape}, {sources[0]}'s is "
                    f"{weights[0][name].shape}"
                )
    average = {
        name: np.mean([t[name].astype(np.float64) for t in weights], axis=0).astype(tensor.dtype)
        for name, tensor in weights[0].items()
    }
    target.mkdir(parents=True, exist_ok=True)
    save_file(average, str(target / "model.safetensors"))
    for name in ["config.json", "metrics.json"]:
        shutil.copy(sources[0] / name, target / name)
    (target / "soup.json").write_text(json.dumps({"averaged": [str(s) for s in sources]}, indent=2))
    print(f"{target}: the mean of {len(sources)} models' {len(average)} tensors")


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    main(pathlib.Path(sys.argv[1]), [pathlib.Path(a) for a in sys.argv[2:]])
