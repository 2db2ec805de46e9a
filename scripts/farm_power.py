"""`wakesteer farm-power` from the Python scripts: flow cases in PyWake's golden-case schema
(docs/wake-model.md §0) in, the same cases with power computed out."""
import json
import pathlib
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent


def model_args(backend, model):
    """`--model` for the surrogate backend, absolute because wakesteer runs from the
    repository root; none for the wake backend or the shipped model."""
    if backend == "surrogate" and model:
        return ["--model", str(pathlib.Path(model).resolve())]
    return []


def farm_power(wakesteer, cases, backend, model=None):
    """The cases as one backend scores them; `model` is the surrogate's directory (default:
    the shipped one, which wakesteer finds relative to the repository root)."""
    cmd = [wakesteer, "farm-power", "--backend", backend, *model_args(backend, model)]
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "cases.json"
        path.write_text(json.dumps({"format": "wakesteer-cases", "meta": {},
                                    "n_cases": len(cases), "cases": cases}))
        out = subprocess.run(cmd + ["--cases", str(path)], check=True, capture_output=True,
                             text=True, cwd=ROOT).stdout
    return json.loads(out)["cases"]
