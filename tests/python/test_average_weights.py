"""`scripts/average_weights.py`, which made stages 45 and 48 from two trained ones each: the mean
of a model and copies of it moved by +d and -d is the model again, and wakesteer loads the
result and predicts what the model does; weights 2 and -1 take a step twice; models that do
not match, and weights that do not sum to 1, are refused by name."""
import json
import pathlib
import shutil
import subprocess
import sys

import numpy as np
from safetensors.numpy import load_file, save_file


ROOT = pathlib.Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "models" / "wakesteer-cpu"
SCRIPT = ROOT / "scripts" / "average_weights.py"


def copy_model(target: pathlib.Path, shift: float) -> pathlib.Path:
    target.mkdir()
    for name in ["config.json", "metrics.json"]:
        shutil.copy(SHIPPED / name, target / name)
    tensors = load_file(str(SHIPPED / "model.safetensors"))
    rng = np.random.default_rng(3)
    moved = {k: v + shift * rng.standard_normal(v.shape).astype(v.dtype) for k, v in tensors.items()}
    save_file(moved, str(target / "model.safetensors"))
    return target


def average(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True)


def farm_power(wakesteer: str, model: pathlib.Path) -> list[float]:
    cases = json.loads((ROOT / "tests" / "golden" / "pywake_cases_rotoravg.json").read_text())
    cases = {"cases": [c for c in cases["cases"] if c["variant"] == "niayifar"][:6]}
    out = subprocess.run([wakesteer, "farm-power", "--cases", "-", "--backend", "surrogate", "--model", str(model)],
                         input=json.dumps(cases), capture_output=True, text=True, check=True)
    return [c["farm_power"] for c in json.loads(out.stdout)["cases"]]


def test_the_mean_of_shifted_copies_is_the_model(tmp_path, wakesteer):
    up, down = copy_model(tmp_path / "up", 0.01), copy_model(tmp_path / "down", -0.01)
    out = tmp_path / "soup"
    done = average(out, up, down)
    assert done.returncode == 0, done.stderr
    original, soup = load_file(str(SHIPPED / "model.safetensors")), load_file(str(out / "model.safetensors"))
    assert soup.keys() == original.keys()
    for name in original:
        np.testing.assert_allclose(soup[name], original[name], atol=1e-6, err_msg=name)
    assert json.loads((out / "soup.json").read_text())["averaged"] == [str(up), str(down)]
    shipped = farm_power(wakesteer, SHIPPED)
    np.testing.assert_allclose(farm_power(wakesteer, out), shipped, rtol=1e-5)
    assert farm_power(wakesteer, up) != shipped  # the shift is large enough to be seen


def test_weights_extrapolate_along_a_fine_tunes_step(tmp_path):
    base, up = copy_model(tmp_path / "base", 0.0), copy_model(tmp_path / "up", 0.01)
    twice = copy_model(tmp_path / "twice", 0.02)
    out = tmp_path / "extrapolated"
    done = average(out, up, base, "--weights", 2, -1)
    assert done.returncode == 0, done.stderr
    got, want = load_file(str(out / "model.safetensors")), load_file(str(twice / "model.safetensors"))
    for name in want:
        np.testing.assert_allclose(got[name], want[name], atol=1e-6, err_msg=name)
    assert json.loads((out / "soup.json").read_text())["weights"] == [2.0, -1.0]

    done = average(tmp_path / "bad", up, base, "--weights", 0.6, 0.6)
    assert done.returncode != 0 and "sum to 1.2" in done.stderr
    done = average(tmp_path / "bad", up, base, "--weights", 1)
    assert done.returncode != 0 and "1 weights for 2 models" in done.stderr


def test_models_that_do_not_match_are_refused(tmp_path):
    base = copy_model(tmp_path / "base", 0.0)
    other = copy_model(tmp_path / "other", 0.0)
    config = json.loads((other / "config.json").read_text())
    config["preset"] = "something-else"
    (other / "config.json").write_text(json.dumps(config))
    done = average(tmp_path / "out", base, other)
    assert done.returncode != 0 and "preset" in done.stderr

    shaped = copy_model(tmp_path / "shaped", 0.0)
    tensors = load_file(str(shaped / "model.safetensors"))
    name = sorted(tensors)[0]
    tensors[name] = np.zeros((*tensors[name].shape, 2), tensors[name].dtype)
    save_file(tensors, str(shaped / "model.safetensors"))
    done = average(tmp_path / "out", base, shaped)
    assert done.returncode != 0 and name in done.stderr

    assert average(tmp_path / "out", base).returncode != 0
