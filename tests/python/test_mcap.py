"""A recording made by wakesteer, read by the MCAP readers Foxglove's stack uses:
`mcap` + `mcap-ros2-support` decode every message, and `pymcap-cli doctor` finds nothing wrong."""
import math
import os
import shutil
import subprocess
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory



def record(wakesteer, tmp_path, seconds=300):
    wind = tmp_path / "wind.csv"
    rows = ["t,speed,direction,ti"] + [
        f"{k},{8 + math.sin(k / 100):.3f},{260 + 20 * k / seconds:.3f},0.07" for k in range(seconds)]
    half = seconds // 2
    rows[half + 1] = f"{half},nan,270,0.07"  # one invalid message, which must be recorded too
    wind.write_text("\n".join(rows) + "\n")
    subprocess.run([wakesteer, "dry-run", "--wind", str(wind), "--unavailable", "WT12", "-o", str(tmp_path)],
                   check=True, capture_output=True)
    return tmp_path / "dry_run_000.mcap"


def test_every_message_decodes(tmp_path, wakesteer):
    path = record(wakesteer, tmp_path)
    counts = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert "config" in meta["wakesteer"] and meta["wakesteer"]["seed"] == "1"
        assert "rosbag2_bagfile_information" in meta["rosbag2"]["serialized_metadata"]
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/wakesteer/decision":
                assert len(decoded.turbine_ids) == 80 and decoded.turbine_ids[11] == "WT12"
                assert decoded.yaw_offset[11] == 0.0 and not decoded.available[11]
                assert all(-25 <= y <= 25 for y in decoded.yaw_offset)
                assert decoded.wind.speed > 0 or decoded.fallback
                assert message.log_time == decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec
            if channel.topic == "/wind_farm/yaw_setpoints":
                for y, h in zip(decoded.yaw_offset, decoded.nacelle_heading):
                    assert abs((decoded.wind_direction - y) % 360 - h) < 1e-9
    assert counts == {"/wind_farm/wind_condition": 300, "/wind_farm/turbine_states": 300,
                      "/wind_farm/yaw_setpoints": 300, "/wakesteer/decision": 29}


def test_pymcap_doctor_finds_nothing_wrong(tmp_path, wakesteer):
    path = record(wakesteer, tmp_path, 120)
    # The venv's scripts sit beside its interpreter, whether or not the venv is activated.
    exe = shutil.which("pymcap-cli", path=os.path.dirname(sys.executable))
    assert exe, "pymcap-cli is installed by scripts/requirements-test.txt"
    out = subprocess.run([exe, "doctor", str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    text = (out.stdout + out.stderr).lower()
    assert "error" not in text and "warning" not in text, out.stdout + out.stderr
