"""Average the weights of surrogate models of one architecture (a "model soup", Wortsman et
al. 2022): stages 41, 45 and 48 and the README's probes. Models fine-tuned from one
another lie in one basin, where the average of their weights is itself a model.

--weights gives a weighted mean, one weight a model, summing to 1; a negative weight
extrapolates past the others (task arithmetic, Ilharco et al. 2023: 2 B - 1 A is fine-tune B's
step from A taken twice), as the README's probes of stage 42 do.

The models' config.json must agree (architecture and normalisation: the average is only
meaningful for one feature scaling), and so must their tensors' names and shapes. The out
directory gets the averaged model.safetensors, the first model's config.json and metrics.json, and
soup.json naming the models averaged and their weights.
"""
import argparse
import json
import pathlib
import shutil
import sys

import numpy as np
from safetensors.numpy import load_file, save_file


def main(target: pathlib.Path, sources: list[pathlib.Path], shares: list[float] | None) -> None:
    if len(sources) < 2:
        sys.exit("name at least two models to average")
    if shares is not None:
        if len(shares) != len(sources):
            sys.exit(f"{len(shares)} weights for {len(sources)} models: give one weight a model")
        # Weights summing to 1 keep every bias and LayerNorm gain on the models' own scale.
        if abs(sum(shares) - 1.0) > 1e-9:
            sys.exit(f"the weights {shares} sum to {sum(shares)}, not 1")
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

    def mean(stack: np.ndarray) -> np.ndarray:
        # np.mean without weights, so that the equal soups made before --weights existed
        # (stage 41 among them) come out the same to the bit.
        return np.mean(stack, axis=0) if shares is None else np.tensordot(shares, stack, axes=1)

    average = {
        name: mean(np.stack([t[name].astype(np.float64) for t in weights])).astype(tensor.dtype)
        for name, tensor in weights[0].items()
    }
    target.mkdir(parents=True, exist_ok=True)
    save_file(average, str(target / "model.safetensors"))
    for name in ["config.json", "metrics.json"]:
        shutil.copy(sources[0] / name, target / name)
    recorded = shares or [1 / len(sources)] * len(sources)
    soup = {"averaged": [str(s) for s in sources], "weights": recorded}
    (target / "soup.json").write_text(json.dumps(soup, indent=2))
    print(f"{target}: the mean of {len(sources)} models' {len(average)} tensors, weighted {recorded}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path, help="directory for the averaged model")
    parser.add_argument("models", type=pathlib.Path, nargs="+", help="model directories")
    parser.add_argument("--weights", type=float, nargs="+", help="one weight a model, summing to 1 (default: equal)")
    args = parser.parse_args()
    main(args.out, args.models, args.weights)
