"""The controller node against an independent DDS implementation: a Cyclone DDS peer on
loopback (shared/reference/cyclone_lo.xml, XCDR1) publishes wind and turbine states for Horns
Rev 1 and checks the setpoints and decisions that come back, then reads the node's own
recording with Python's MCAP reader."""
import contextlib
import os
import re
import signal
import subprocess
import time
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CYCLONE_XML = os.path.abspath(os.path.join(ROOT, "..", "shared", "reference", "cyclone_lo.xml"))
# Cyclone reads its configuration when the library loads: set it before the import.
os.environ["CYCLONEDDS_URI"] = "file://" + CYCLONE_XML

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64, int32, sequence, uint32, uint64  # noqa: E402
import cyclonedds.idl.annotations as annotate  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402


@dataclass
@annotate.final
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
@annotate.final
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
@annotate.final
class WindCondition(IdlStruct, typename="wakesteer_msgs::msg::dds_::WindCondition_"):
    header: Header
    speed: float64
    direction: float64
    turbulence_intensity: float64


@dataclass
@annotate.final
class TurbineState(IdlStruct, typename="wakesteer_msgs::msg::dds_::TurbineState_"):
    turbine_id: str
    available: bool
    yaw_offset: float64
    power: float64
    wind_speed: float64


@dataclass
@annotate.final
class TurbineStates(IdlStruct, typename="wakesteer_msgs::msg::dds_::TurbineStates_"):
    header: Header
    turbines: sequence[TurbineState]


@dataclass
@annotate.final
class YawSetpoints(IdlStruct, typename="wakesteer_msgs::msg::dds_::YawSetpoints_"):
    header: Header
    wind_direction: float64
    turbine_ids: sequence[str]
    yaw_offset: sequence[float64]
    nacelle_heading: sequence[float64]


@dataclass
@annotate.final
class Decision(IdlStruct, typename="wakesteer_msgs::msg::dds_::Decision_"):
    header: Header
    sequence: uint64
    wind: WindCondition
    objective: str
    optimiser: str
    turbine_ids: sequence[str]
    available: sequence[bool]
    yaw_offset: sequence[float64]
    predicted_power: sequence[float64]
    predicted_farm_power: float64
    baseline_farm_power: float64
    evaluations: uint32
    compute_seconds: float64
    fallback: str
    recording: str


@dataclass
@annotate.final
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


def qos(depth, transient_local=False):
    return Qos(Policy.Reliability.Reliable(1_000_000_000),
               Policy.Durability.TransientLocal if transient_local else Policy.Durability.Volatile,
               Policy.History.KeepLast(depth), Policy.DataRepresentation(use_cdrv0_representation=True))


IDS = [f"WT{i:02d}" for i in range(1, 81)]


@contextlib.contextmanager
def wakesteer_node(binary, log_path, args, env):
    """Runs `wakesteer ARGS` (a node) with its log in a file, then stops it with Ctrl-C and
    asserts a clean exit."""
    with open(log_path, "w") as log:
        node = subprocess.Popen([binary, *args], env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            yield node
        finally:
            node.send_signal(signal.SIGINT)
            try:
                node.wait(timeout=20)
            except subprocess.TimeoutExpired:
                node.kill()
                node.wait()
    assert node.returncode == 0, log_path.read_text()[-3000:]


def controller_config(tmp_path, extra=""):
    """A controller on Horns Rev 1 deciding every 2 s, recording to tmp_path/rec."""
    config = tmp_path / "controller.yaml"
    config.write_text(
        f"layout: {ROOT}/config/layouts/hornsrev1.yaml\n"
        "control_period: 2.0\nsetpoint_period: 0.5\n"
        "objective: {rotor_average: centre}\n"
        "control: {budget_evaluations: 3000, wind_timeout: 4.0, filter_seconds: 5.0, max_step: 25.0}\n"
        f"recording: {{dir: {tmp_path}/rec}}\n" + extra)
    return config


def plant_config(tmp_path, rest):
    """A plant on Horns Rev 1 in steady, noiseless wind from 270°, with the keys `rest`."""
    config = tmp_path / "plant.yaml"
    config.write_text(
        f"layout: {ROOT}/config/layouts/hornsrev1.yaml\n"
        "wind: {kind: generator, direction: 270.0, veer: 0.0, direction_std: 0.0, speed_std: 0.0, ti_std: 0.0}\n"
        "noise: {direction_std: 0.0, speed_std: 0.0}\n" + rest)
    return config


def keystore(tmp_path, wakesteer, enclave):
    """A keystore in tmp_path/keys with the one enclave named."""
    keys = tmp_path / "keys"
    for args in (["create", str(keys)], ["enclave", str(keys), enclave]):
        subprocess.run([wakesteer, "keystore", *args], check=True, capture_output=True)
    return keys


def controller_peer(dp):
    """The peer's side of the controller's topics: wind and states writers, setpoint and
    decision readers."""
    return (DataWriter(dp, Topic(dp, "rt/wind_farm/wind_condition", WindCondition), qos=qos(10)),
            DataWriter(dp, Topic(dp, "rt/wind_farm/turbine_states", TurbineStates), qos=qos(10)),
            DataReader(dp, Topic(dp, "rt/wind_farm/yaw_setpoints", YawSetpoints), qos=qos(1, True)),
            DataReader(dp, Topic(dp, "rt/wakesteer/decision", Decision), qos=qos(10)))


def recorded_messages(folder):
    """Every message of the MCAP files in folder, decoded, by topic."""
    recorded = {}
    for path in sorted(folder.glob("*.mcap")):
        with open(path, "rb") as f:
            for _, channel, _, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                recorded.setdefault(channel.topic, []).append(decoded)
    return recorded


def test_cyclone_peer_steers_horns_rev(tmp_path, wakesteer):
    assert os.path.exists(CYCLONE_XML), CYCLONE_XML
    domain = 40 + os.getpid() % 150
    config = controller_config(tmp_path)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOCALHOST_ONLY="1", WAKESTEER_LOG="warn,rustdds=error")
    with wakesteer_node(wakesteer, tmp_path / "node.log", ["run", "--config", str(config)], env):
        wind_w, states_w, sp_r, dec_r = controller_peer(DomainParticipant(domain))
        decisions, setpoints, received = [], [], set()

        def pump(seconds, send_wind, until=lambda: False):
            end = time.time() + seconds
            while time.time() < end and not until():
                now = time.time()
                h = Header(Time(int(now), int((now % 1) * 1e9)), "")
                if send_wind:
                    wind_w.write(WindCondition(h, 8.0, 270.0, 0.06))
                states_w.write(TurbineStates(h, [TurbineState(i, i != "WT05", 0.0, 1e5, float("nan")) for i in IDS]))
                new = dec_r.take(N=20)
                received.update(d.sequence for d in new)
                decisions.extend(new)
                setpoints.extend(sp_r.take(N=20))
                time.sleep(0.25)

        # Discovery over loopback unicast takes several seconds; then two steering decisions.
        pump(45, send_wind=True, until=lambda: sum(not d.fallback for d in decisions) >= 2)
        steering = [d for d in decisions if not d.fallback]
        assert steering, (f"no decision without fallback: {[d.fallback for d in decisions]}, "
                          f"{len(setpoints)} setpoints; node log:\n" + (tmp_path / "node.log").read_text()[-3000:])
        d = steering[-1]
        assert list(d.turbine_ids) == IDS
        assert d.predicted_farm_power > d.baseline_farm_power, "aligned wind: a positive predicted gain"
        assert not d.available[4] and d.yaw_offset[4] == 0.0, "WT05 unavailable: commanded 0"
        assert d.predicted_power[4] == 0.0, "WT05 absent from the optimised farm"
        assert setpoints and all(list(s.turbine_ids) == IDS for s in setpoints)
        assert all(-25.0 <= y <= 25.0 for s in setpoints for y in s.yaw_offset)
        assert any(y != 0.0 for y in setpoints[-1].yaw_offset)

        decisions.clear(), setpoints.clear()
        pump(15, send_wind=False, until=lambda: any("stale wind" in d.fallback for d in decisions))
        pump(1.5, send_wind=False)  # the setpoints that follow the fallback
        stale = [d for d in decisions if "stale wind" in d.fallback]
        assert stale, [d.fallback for d in decisions]
        assert all(y == 0.0 for y in setpoints[-1].yaw_offset), "no wind: zero offsets"
    recorded = recorded_messages(tmp_path / "rec")
    assert recorded, "the node recorded"
    assert {d.sequence for d in recorded["/wakesteer/decision"]} >= received, "every decision it sent is recorded"
    assert any(w.speed == 8.0 and w.direction == 270.0 for w in recorded["/wind_farm/wind_condition"]), \
        "the peer's inputs are recorded"
    assert any(not t.available for s in recorded["/wind_farm/turbine_states"] for t in s.turbines)
    assert all(-25.0 <= y <= 25.0 for s in recorded["/wind_farm/yaw_setpoints"] for y in s.yaw_offset)


def test_cyclone_peer_drives_the_plant(tmp_path, wakesteer):
    """The plant node against Cyclone: the peer hears /clock, wind and turbine states, and a
    setpoint it publishes turns WT01's yaw drive at 0.3 deg/s once it passes the deadband."""
    domain = 40 + (os.getpid() + 77) % 150
    config = plant_config(tmp_path, "outages: [{turbine: WT05, start: 0.0, end: 1000.0}]\n"
                                    "duration: 120.0\nspeed: 5.0\nwait_for_controller: 60.0\n")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOCALHOST_ONLY="1", WAKESTEER_LOG="warn")
    with wakesteer_node(wakesteer, tmp_path / "plant.log", ["plant", "--config", str(config)], env):
        dp = DomainParticipant(domain)
        clock_r = DataReader(dp, Topic(dp, "rt/clock", Clock), qos=qos(1))
        states_r = DataReader(dp, Topic(dp, "rt/wind_farm/turbine_states", TurbineStates), qos=qos(10))
        wind_r = DataReader(dp, Topic(dp, "rt/wind_farm/wind_condition", WindCondition), qos=qos(10))
        sp_w = DataWriter(dp, Topic(dp, "rt/wind_farm/yaw_setpoints", YawSetpoints), qos=qos(1, True))
        clocks, states, winds = [], [], []
        end = time.time() + 60
        while time.time() < end:
            now = time.time()
            h = Header(Time(int(now), int((now % 1) * 1e9)), "")
            sp_w.write(YawSetpoints(h, 270.0, IDS, [20.0] + [0.0] * 79, [250.0] + [270.0] * 79))
            clocks += [c.clock.sec + c.clock.nanosec * 1e-9 for c in clock_r.take(N=100)]
            states += states_r.take(N=100)
            winds += wind_r.take(N=100)
            if states and states[-1].header.stamp.sec >= 30:
                break
            time.sleep(0.2)
        assert clocks and max(clocks) > 0, "the plant's /clock advances once a controller speaks"
        assert winds and all(w.direction == 270.0 and w.speed == 8.0 for w in winds)
        last = states[-1]
        t = last.header.stamp.sec + last.header.stamp.nanosec * 1e-9
        ids = [s.turbine_id for s in last.turbines]
        assert ids == IDS
        wt01 = last.turbines[0]
        assert 0 < wt01.yaw_offset <= min(20.0, 0.3 * t + 1e-9), (wt01.yaw_offset, t)
        assert not last.turbines[4].available and last.turbines[4].power == 0.0, "WT05 is out"
        assert all(s.yaw_offset == 0.0 for s in last.turbines[1:]), "the others stay aligned"


def test_an_unsecured_peer_cannot_steer_a_secured_controller(tmp_path, wakesteer):
    """DDS Security: a controller secured with its enclave (`wakesteer keystore`) neither
    takes the unauthenticated Cyclone peer's wind and turbine states (its recording holds
    none) nor lets the peer read its setpoints and decisions, while it goes on deciding."""
    keys = keystore(tmp_path, wakesteer, "/wakesteer/controller")
    domain = 40 + (os.getpid() + 33) % 150
    config = controller_config(tmp_path, f"security: {{keystore: {keys}}}\n")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOCALHOST_ONLY="1", WAKESTEER_LOG="warn,rustdds=error")
    with wakesteer_node(wakesteer, tmp_path / "node.log", ["run", "--config", str(config)], env):
        wind_w, states_w, sp_r, dec_r = controller_peer(DomainParticipant(domain))
        heard = 0
        # Longer than the unsecured test needs to discover the node and get two decisions.
        end = time.time() + 25
        while time.time() < end:
            now = time.time()
            h = Header(Time(int(now), int((now % 1) * 1e9)), "")
            wind_w.write(WindCondition(h, 8.0, 270.0, 0.06))
            states_w.write(TurbineStates(h, [TurbineState(i, True, 0.0, 1e5, float("nan")) for i in IDS]))
            heard += len(dec_r.take(N=20)) + len(sp_r.take(N=20))
            time.sleep(0.25)
        assert heard == 0, f"the unauthenticated peer read {heard} setpoints and decisions"
    recorded = recorded_messages(tmp_path / "rec")
    assert len(recorded.get("/wakesteer/decision", [])) >= 5, "the node went on deciding"
    assert all(d.fallback for d in recorded["/wakesteer/decision"]), "with no wind it takes"
    for topic in ("/wind_farm/wind_condition", "/wind_farm/turbine_states"):
        assert not recorded.get(topic), f"{len(recorded[topic])} samples of the peer's {topic} taken"


def stamp(t):
    return Time(int(t), int((t % 1) * 1e9))


def test_a_flooding_peer_is_dropped_and_counted_while_decisions_keep_time(tmp_path, wakesteer):
    """A peer floods wind at 1 kHz for 20 s, sending one sample in ten twice and one in ten
    stamped a second old from 200°: the node drops and counts those (the filtered direction
    stays 270°), and goes on deciding every control period, each decision reaching the peer
    within the period. Every wind sample written once the node heard the peer is recorded or
    counted as lost in DDS (its keep-last queue overwritten while the node optimised)."""
    domain = 40 + (os.getpid() + 111) % 150
    config = controller_config(tmp_path)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOCALHOST_ONLY="1", WAKESTEER_LOG="warn,rustdds=error")
    log = tmp_path / "node.log"
    with wakesteer_node(wakesteer, log, ["run", "--config", str(config)], env):
        wind_w, states_w, sp_r, dec_r = controller_peer(DomainParticipant(domain))
        states = lambda t: TurbineStates(Header(stamp(t), ""), [TurbineState(i, True, 0.0, 1e5, float("nan")) for i in IDS])
        # Discovery first, at an ordinary rate, until the node steers.
        end, discovery = time.time() + 45, []
        while time.time() < end and not any(not d.fallback for d in dec_r.take(N=20)):
            now = time.time()
            discovery.append(stamp(now))
            wind_w.write(WindCondition(Header(discovery[-1], ""), 8.0, 270.0, 0.06))
            states_w.write(states(now))
            time.sleep(0.25)
        start, sent, repeats, next_states, arrived = time.time(), 0, 0, 0.0, []
        while time.time() < start + 20:
            now = time.time()
            w = WindCondition(Header(stamp(now), ""), 8.0, 270.0, 0.06)
            wind_w.write(w)
            sent += 1
            if sent % 10 == 0:
                wind_w.write(w)
                repeats += 1
            elif sent % 10 == 5:
                wind_w.write(WindCondition(Header(stamp(now - 1.0), ""), 8.0, 200.0, 0.06))
                repeats += 1
            if now >= next_states:
                states_w.write(states(now))
                next_states = now + 0.1
            arrived += [(time.time(), d) for d in dec_r.take(N=20)]
            time.sleep(max(0.0, start + sent / 1000 - time.time()))
        rate = sent / (time.time() - start)
    summary = log.read_text()
    assert rate > 800, f"the peer reached only {rate:.0f} Hz"
    during = [(t, d) for t, d in arrived if d.header.stamp.sec + d.header.stamp.nanosec * 1e-9 >= start]
    assert len(during) >= 9, f"{len(during)} decisions in 20 s of flood at 2 s: {summary[-2000:]}"
    for t, d in during:
        decided = d.header.stamp.sec + d.header.stamp.nanosec * 1e-9
        assert t - decided < 2.0, f"decision {d.sequence} reached the peer {t - decided:.2f} s after it was due"
        assert not d.fallback, d.fallback
        assert abs(d.wind.direction - 270.0) < 0.5, f"an old sample entered the filter: {d.wind.direction}"
    m = re.search(r"dropped as repeats or out of order: (\d+) wind, (\d+) turbine states; "
                  r"lost in DDS before read: (\d+) wind, \d+ turbine states", summary)
    assert m, summary[-2000:]
    dropped, lost = int(m.group(1)), int(m.group(3))
    recorded = recorded_stamps(tmp_path / "rec", "/wind_farm/wind_condition")
    heard_from = min(recorded)
    written = sum(1 for s in discovery if (s.sec, s.nanosec) >= heard_from) + sent + repeats
    lags = [t - (d.header.stamp.sec + d.header.stamp.nanosec * 1e-9) for t, d in during]
    print(f"flood: {sent} wind samples at {rate:.0f} Hz, {repeats} repeats and old ones, {dropped} dropped; "
          f"{written} written once heard, {len(recorded)} recorded, {lost} lost in DDS; "
          f"{len(during)} decisions, latest reaching the peer {max(lags):.3f} s after it was due")
    # The last few may still be in flight when the node stops.
    assert 0 <= written - len(recorded) - lost <= 20, f"{written} written, {len(recorded)} recorded, {lost} lost"
    # DDS drops some of a flooded keep-last queue; of the repeats and old ones it delivers, all count.
    assert repeats * (1 - lost / written) / 2 <= dropped <= repeats, f"dropped {dropped} of {repeats} repeats and old samples"
    assert m.group(2) == "0"


def recorded_stamps(rec, topic):
    """The header stamps (sec, nanosec) of the messages on `topic` in the recording `rec`."""
    stamps = []
    for path in sorted(rec.glob("*.mcap")):
        with open(path, "rb") as f:
            for _, _, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=[topic]):
                stamps.append((msg.header.stamp.sec, msg.header.stamp.nanosec))
    return stamps


def test_an_unsecured_peer_cannot_turn_a_secured_plants_turbines(tmp_path, wakesteer):
    """The plant's side of DDS Security: a plant secured with its enclave hears none of the
    unauthenticated peer's setpoints (WT01 to 20°, well past the deadband): it waits for a
    controller in vain, runs its minute of sim time, and no yaw drive starts."""
    keys = keystore(tmp_path, wakesteer, "/wakesteer/plant")
    domain = 40 + (os.getpid() + 55) % 150
    config = plant_config(tmp_path, "outages: []\nduration: 60.0\nspeed: 5.0\nwait_for_controller: 10.0\n"
                                    f"security: {{keystore: {keys}}}\n")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOCALHOST_ONLY="1", WAKESTEER_LOG="warn,rustdds=error")
    plant = subprocess.Popen([wakesteer, "plant", "--config", str(config)], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    dp = DomainParticipant(domain)
    sp_w = DataWriter(dp, Topic(dp, "rt/wind_farm/yaw_setpoints", YawSetpoints), qos=qos(1, True))
    try:
        end = time.time() + 60
        while plant.poll() is None and time.time() < end:
            now = time.time()
            sp_w.write(YawSetpoints(Header(stamp(now), ""), 270.0, IDS, [20.0] + [0.0] * 79, [250.0] + [270.0] * 79))
            time.sleep(0.2)
        out, _ = plant.communicate(timeout=30)
    finally:
        if plant.poll() is None:
            plant.kill()
    assert plant.returncode == 0, out[-3000:]
    assert "no controller after 10 s" in out, out[-3000:]
    assert re.search(r"\d+ s of sim time, energy [0-9.]+ MWh, yaw travel 0.0 deg in 0 drive starts", out), out[-3000:]


def recorded_decisions(path):
    """The decisions in one MCAP file, read record by record up to a torn end (a file the
    disk filled under)."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    schemas, channels, decisions, factory = {}, {}, [], DecoderFactory()
    with open(path, "rb") as f:
        try:
            for r in StreamReader(f).records:
                if isinstance(r, Schema):
                    schemas[r.id] = r
                elif isinstance(r, Channel):
                    channels[r.id] = r
                elif isinstance(r, Message) and channels[r.channel_id].topic == "/wakesteer/decision":
                    ch = channels[r.channel_id]
                    decisions.append(factory.decoder_for("cdr", schemas[ch.schema_id])(r.data))
        except Exception:
            pass  # the torn end
    return decisions


def test_a_full_recording_disk_is_said_on_the_decision_stream_and_recording_resumes(tmp_path, wakesteer):
    """The node records to a 2 MiB tmpfs in a mount namespace of its own (so root), which a
    filler file fills mid-run: the node goes on steering, its decisions say the recording
    failed and why, and once the filler is gone the recording resumes (within its 10-s
    retry); every decision the peer had before the disk filled is in the torn first file,
    and those after the resume in the next."""
    domain = 40 + (os.getpid() + 133) % 150
    rec, kept = tmp_path / "rec", tmp_path / "kept"
    rec.mkdir(), kept.mkdir()
    config = controller_config(tmp_path)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOCALHOST_ONLY="1", WAKESTEER_LOG="warn,rustdds=error")
    script = (f"mount -t tmpfs -o size=2m tmpfs {rec} && {wakesteer} run --config {config}; rc=$?; "
              f"cp -a {rec}/. {kept}/; exit $rc")
    log = tmp_path / "node.log"
    shell = subprocess.Popen(["unshare", "--mount", "--propagation", "private", "sh", "-c", script],
                             env=env, stdout=open(log, "w"), stderr=subprocess.STDOUT)
    inside = lambda *cmd: subprocess.run(["nsenter", "-t", str(shell.pid), "-m", *cmd], capture_output=True)
    wind_w, states_w, sp_r, dec_r = controller_peer(DomainParticipant(domain))
    received = []

    def pump(seconds, until):
        end = time.time() + seconds
        while time.time() < end and not until():
            now = time.time()
            wind_w.write(WindCondition(Header(stamp(now), ""), 8.0, 270.0, 0.06))
            states_w.write(TurbineStates(Header(stamp(now), ""), [TurbineState(i, True, 0.0, 1e5, float("nan")) for i in IDS]))
            received.extend(dec_r.take(N=20))
            time.sleep(0.25)
        return until()

    failing = lambda d: "recording failed" in d.recording
    try:
        assert pump(45, lambda: sum(not d.fallback for d in received) >= 3), log.read_text()[-3000:]
        before = {d.sequence for d in received}
        inside("sh", "-c", f"cat /dev/zero > {rec}/filler")  # fails once the disk is full
        assert pump(20, lambda: any(map(failing, received))), [d.recording for d in received]
        first = next(d for d in received if failing(d))
        assert "No space left on device" in first.recording, first.recording
        n = len(received)
        pump(4, lambda: False)
        assert len(received) > n and all(not d.fallback and any(d.yaw_offset) for d in received[n:]), \
            "control goes on while the recording fails"
        inside("rm", f"{rec}/filler")
        resumed = lambda: any(not d.recording for d in received if d.sequence > first.sequence)
        assert pump(25, resumed), [d.recording for d in received[-8:]]
        after = {d.sequence for d in received if d.sequence > first.sequence and not d.recording}
    finally:
        children = subprocess.run(["pgrep", "-P", str(shell.pid)], capture_output=True, text=True).stdout.split()
        for pid in children:
            os.kill(int(pid), signal.SIGINT)
        shell.wait(timeout=30)
    assert shell.returncode == 0, log.read_text()[-3000:]
    files = sorted(kept.glob("*.mcap"))
    assert len(files) >= 2, files
    recorded = [{d.sequence for d in recorded_decisions(f)} for f in files]
    assert before <= recorded[0], f"flushed decisions lost: {sorted(before - recorded[0])}"
    assert after <= set().union(*recorded[1:]), f"not recorded after the resume: {sorted(after - set().union(*recorded[1:]))}"
    print(f"full disk: decisions {sorted(before)} before, first failing {first.sequence}: {first.recording!r}; "
          f"{len(after)} after the resume; files {[f.name for f in files]}")
