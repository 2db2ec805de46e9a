"""The hostile-input suite: every bad input in tests/golden/hostile/*.yaml through the binary.

Each case runs in a directory of its own, holding only its input files. A case expects one of
two outcomes:
- `refuse: TEXT` (or a list of texts): exit status not 0, each TEXT in stderr, no panic, no Rust debug text, and the
  directory left as it was found;
- `answer: TEXT`: exit status 0 and TEXT in stdout (a legitimate value, a sane answer).

Anything else is classed as `crashed` (a panic or a signal), `unbounded` (past the time limit,
over the memory limit, or an allocation failure), `accepted` (exit 0 where a refusal was
due), `unclear` (refused without the expected text, or with debug text) or `left behind`
(a refused command that changed its directory).

Placeholders in arguments and files: `{root}` (this checkout), `{dir}` (the case's directory)
and `{fixture:NAME}` (a dataset or recording made once per run by the binary under test, or a
shipped model; NAME/ in the case's directory when the case lists it under `copy`, so that it
can be damaged).

`python tests/python/hostile.py [--bin PATH]` prints the count of each outcome and every case
that did not meet its expectation: the before/after figure for any build.
"""
from __future__ import annotations

import argparse
import collections
import dataclasses
import hashlib
import json
import os
import pathlib
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml
from mcap.reader import make_reader
from mcap.writer import Writer
from safetensors.numpy import load_file, save_file

ROOT = pathlib.Path(__file__).resolve().parents[2]
CASES = ROOT / "tests" / "golden" / "hostile"
# Kill a case after this long: a hostile input must be refused in seconds, not minutes.
TIME_LIMIT_S = 30.0
# A command may not use more (peak resident set) than this on any input.
MEMORY_LIMIT = 2 * 1024**3
# Address-space cap, so that a runaway allocation fails instead of swapping the machine.
ADDRESS_SPACE = 6 * 1024**3
# Debug formatting that must never reach a user.
DEBUG_TEXT = re.compile(r"\b(Some|Exactly|Os|Error|IoError|ImageError)\s*[({]|\{ kind: ")


@dataclasses.dataclass
class Case:
    file: str
    name: str
    args: list[str]
    refuse: str | list[str] | None = None
    answer: str | None = None
    files: dict[str, str] = dataclasses.field(default_factory=dict)
    copy: list[str] = dataclasses.field(default_factory=list)
    damage: str | None = None
    env: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def id(self) -> str:
        return f"{self.file}: {self.name}"


@dataclasses.dataclass
class Result:
    outcome: str
    detail: str
    seconds: float
    peak_bytes: int


def load_cases() -> list[Case]:
    cases = []
    for path in sorted(CASES.glob("*.yaml")):
        for raw in yaml.safe_load(path.read_text()):
            case = Case(file=path.stem, **raw)
            case.args = [str(a) for a in case.args]
            if (case.refuse is None) == (case.answer is None):
                raise ValueError(f"{case.id}: give exactly one of refuse and answer")
            cases.append(case)
    return cases


class Fixtures:
    """A dataset, a recording and an operation dataset, made once by the binary under test,
    and the shipped models:
    `model` the graph transformer (models/wakesteer-cpu), `residual` the residual surrogate."""

    RECIPES = {
        "dataset": [["datagen", "--kind", "standard", "--scenarios", "40", "--max-turbines", "6",
                     "--scenarios-per-file", "20", "-o", "{out}"]],
        "recording": [["dry-run", "--config", "{root}/config/controller.yaml",
                       "--wind", "{out}.csv", "-o", "{out}"]],
        # Half an hour of the learning campaign on the default plant, as a dataset.
        "operation": [["simulate", "--config", "{root}/config/campaign.yaml", "--minutes", "30",
                       "--plant-config", "{root}/config/plant.yaml", "-o", "{out}.rec"],
                      ["dataset", "from-recordings", "{out}.rec/simulate_000.mcap",
                       "--block-minutes", "1", "-o", "{out}"]],
    }
    WIND = "t,speed,direction,ti\n0,8,270,0.06\n30,8,271,0.06\n60,8.2,272,0.06\n"

    def __init__(self, binary: str, work: pathlib.Path):
        self.binary, self.work, self.made = binary, work, {}

    def get(self, name: str) -> pathlib.Path:
        if name == "model":
            return ROOT / "models" / "wakesteer-cpu"
        if name == "residual":
            return ROOT / "models" / "wakesteer-residual"
        if name not in self.made:
            out = self.work / name
            if name == "recording":
                out.with_suffix(".csv").write_text(self.WIND)
            for args in self.RECIPES[name]:
                args = [a.format(out=out, root=ROOT) for a in args]
                done = subprocess.run([self.binary, *args], capture_output=True, text=True,
                                      cwd=self.work)
                if done.returncode != 0:
                    raise RuntimeError(f"fixture {name}: {' '.join(args)}: {done.stderr}")
            self.made[name] = out
        return self.made[name]


def expand(text: str, case_dir: pathlib.Path, fixtures: Fixtures, copied: set[str]) -> str:
    def fixture(m: re.Match) -> str:
        name = m.group(1)
        return str(case_dir / name) if name in copied else str(fixtures.get(name))

    text = re.sub(r"\{fixture:(\w+)\}", fixture, text)
    return text.replace("{root}", str(ROOT)).replace("{dir}", str(case_dir))


def damage(kind: str, case_dir: pathlib.Path) -> None:
    """The named damage to the copied fixture in `case_dir`."""
    if kind in ("nan_label", "nan_weights", "huge_weights"):
        if kind == "nan_label":
            target = "dataset"
        else:
            target = "residual" if (case_dir / "residual").exists() else "model"
        path = sorted((case_dir / target).glob("*.safetensors"))[0]
        tensors = load_file(str(path))
        for key, value in tensors.items():
            if kind == "nan_label" and key == "power":
                value = value.copy()
                value.flat[3] = np.nan
            elif kind != "nan_label" and value.dtype.kind == "f":
                value = np.full_like(value, np.nan if kind == "nan_weights" else 1e30)
            tensors[key] = value
        save_file(tensors, str(path))
        if kind == "nan_label":
            # Keep the checksums right, so that the label itself is what must be refused.
            manifest_path = case_dir / target / "manifest.json"
            manifest = json.loads(manifest_path.read_text())
            digest = hashlib.sha256(path.read_bytes()).hexdigest()
            for entry in manifest["files"]:
                if entry["name"] == path.name:
                    entry["sha256"] = digest
                    entry["bytes"] = path.stat().st_size
            manifest_path.write_text(json.dumps(manifest, indent=2))
    elif kind == "bitflip":
        path = sorted((case_dir / "recording").glob("*.mcap"))[0]
        data = bytearray(path.read_bytes())
        for at in range(len(data) // 3, len(data) // 3 + 64):
            data[at] ^= 0xFF
        path.write_bytes(bytes(data))
    elif kind == "manifest_type":
        path = case_dir / "dataset" / "manifest.json"
        path.write_text(path.read_text().replace('"scenarios":', '"scenarios": "many", "x":', 1))
    elif kind == "cut":
        path = sorted((case_dir / "recording").glob("*.mcap"))[0]
        data = path.read_bytes()
        path.write_bytes(data[: len(data) * 3 // 4])
    elif kind == "no_messages":
        # The session's metadata, as a recorder writes it first, and not one message.
        path = sorted((case_dir / "recording").glob("*.mcap"))[0]
        with open(path, "rb") as f:
            metadata = [(m.name, dict(m.metadata)) for m in make_reader(f).iter_metadata()]
        with open(path, "wb") as f:
            writer = Writer(f)
            writer.start(profile="ros2", library="hostile.py")
            for name, values in metadata:
                writer.add_metadata(name, values)
            writer.finish()
    elif kind == "empty_recording":
        path = sorted((case_dir / "recording").glob("*.mcap"))[0]
        path.write_bytes(b"")
    else:
        raise ValueError(f"unknown damage {kind!r}")


def snapshot(directory: pathlib.Path) -> dict[str, int]:
    return {str(p.relative_to(directory)): (p.stat().st_size if p.is_file() else -1)
            for p in directory.rglob("*")}


def limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def run_case(case: Case, binary: str, fixtures: Fixtures, parent: pathlib.Path) -> Result:
    case_dir = pathlib.Path(tempfile.mkdtemp(prefix="case-", dir=parent))
    for name in case.copy:
        source = fixtures.get(name)
        shutil.copytree(source, case_dir / name)
    copied = set(case.copy)
    for name, text in case.files.items():
        (case_dir / name).parent.mkdir(parents=True, exist_ok=True)
        (case_dir / name).write_text(expand(text, case_dir, fixtures, copied))
    if case.damage:
        damage(case.damage, case_dir)
    args = [expand(a, case_dir, fixtures, copied) for a in case.args]
    before = snapshot(case_dir)
    env = {**os.environ, "ROS_LOCALHOST_ONLY": "1", **case.env}
    env.pop("WAKESTEER_LOG", None)
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.monotonic()
        child = subprocess.Popen([binary, *args], cwd=case_dir, env=env, stdout=out,
                                 stderr=err, preexec_fn=limit_memory, start_new_session=True)
        timed_out = False
        # wait4 gives this child's own peak resident set, not the largest of all children.
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                break
            if not timed_out and time.monotonic() - start > TIME_LIMIT_S:
                os.killpg(child.pid, signal.SIGKILL)
                timed_out = True
            time.sleep(0.02)
        child.returncode = os.waitstatus_to_exitcode(status)
        seconds = time.monotonic() - start
        peak = usage.ru_maxrss * 1024
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
    stdout, stderr = stdout.decode(errors="replace"), stderr.decode(errors="replace")
    changed = snapshot(case_dir) != before
    shutil.rmtree(case_dir, ignore_errors=True)
    tail = stderr.strip().splitlines()[-3:] if stderr.strip() else stdout.strip().splitlines()[-3:]
    detail = f"exit {child.returncode}, {seconds:.1f} s: " + " | ".join(tail)
    if timed_out or "memory allocation of" in stderr or peak > MEMORY_LIMIT:
        return Result("unbounded", detail, seconds, peak)
    if child.returncode < 0 or "panicked at" in stderr:
        return Result("crashed", detail, seconds, peak)
    if case.answer is not None:
        ok = child.returncode == 0 and case.answer in stdout
        return Result("answered" if ok else "wrong answer", detail, seconds, peak)
    if child.returncode == 0:
        return Result("accepted", detail, seconds, peak)
    wanted = [case.refuse] if isinstance(case.refuse, str) else case.refuse
    if not all(w in stderr for w in wanted) or DEBUG_TEXT.search(stderr):
        return Result("unclear", detail, seconds, peak)
    if changed:
        return Result("left behind", detail, seconds, peak)
    return Result("refused", detail, seconds, peak)


def expected(case: Case) -> str:
    return "refused" if case.refuse is not None else "answered"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=str(ROOT / "target" / "debug" / "wakesteer"))
    parser.add_argument("-k", default="", help="only cases whose id contains this")
    options = parser.parse_args()
    cases = [c for c in load_cases() if options.k in c.id]
    counts = collections.Counter()
    slowest = (0.0, "")
    largest = (0, "")
    with tempfile.TemporaryDirectory(prefix="hostile-") as work:
        work = pathlib.Path(work)
        (work / "fixtures").mkdir()
        fixtures = Fixtures(options.bin, work / "fixtures")
        for case in cases:
            result = run_case(case, options.bin, fixtures, work)
            counts[result.outcome] += 1
            slowest = max(slowest, (result.seconds, case.id))
            largest = max(largest, (result.peak_bytes, case.id))
            if result.outcome != expected(case):
                print(f"{result.outcome:12} {case.id}\n             {result.detail}")
    print(f"\n{len(cases)} cases: " + ", ".join(f"{n} {k}" for k, n in counts.most_common()))
    print(f"slowest {slowest[0]:.1f} s ({slowest[1]}); "
          f"largest {largest[0] / 2**20:.0f} MiB ({largest[1]})")
    return 0 if all(k in ("refused", "answered") for k in counts) else 1


if __name__ == "__main__":
    sys.exit(main())
