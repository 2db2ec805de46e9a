"""How far a sim-time controller's decisions lag its turbine states, from its recordings.

    python scripts/backlog.py REC.mcap [REC.mcap ...] [--json OUT]

A sim-time node records each input at its stamp and each decision at its instant, in the
order it handled them. A decision is behind when states stamped at or before its instant were
handled after it (they waited in a queue while it decided); its age is its instant less the
newest states stamp handled before it. Prints the decisions, the late states, the largest age
and how many states were recorded; a node that keeps up has no late states and ages below one
publish period.
"""
from __future__ import annotations

import argparse
import json
import sys

from mcap.reader import make_reader

STATES = "/wind_farm/turbine_states"
DECISION = "/wakesteer/decision"


def backlog(paths: list[str]) -> dict:
    decisions: list[int] = []  # instants [ns], in handling order
    states: list[tuple[int, int]] = []  # (position in handling order, stamp [ns])
    order = 0
    for path in paths:
        with open(path, "rb") as f:
            # File order is the order the node handled the messages.
            for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
                if channel.topic == DECISION:
                    decisions.append((order, message.log_time))
                elif channel.topic == STATES:
                    states.append((order, message.publish_time))
                order += 1
    late = 0
    worst_age = 0
    k = 0
    newest = None
    for position, instant in decisions:
        while k < len(states) and states[k][0] < position:
            newest = states[k][1] if newest is None else max(newest, states[k][1])
            k += 1
        # The plant stamps its states in order: the late ones follow at once.
        j = k
        while j < len(states) and states[j][1] <= instant:
            j += 1
        late += j - k
        if newest is not None:
            worst_age = max(worst_age, instant - newest)
    return {
        "decisions": len(decisions),
        "states": len(states),
        "late_states": late,
        "max_age_s": worst_age / 1e9,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recordings", nargs="+")
    parser.add_argument("--json")
    args = parser.parse_args()
    result = backlog(args.recordings)
    print(
        f"{result['decisions']} decisions, {result['states']} turbine states recorded: "
        f"{result['late_states']} handled after a decision they were due for; "
        f"newest states at most {result['max_age_s']:.3f} s older than a decision"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
