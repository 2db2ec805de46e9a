"""What a stranger on the farm network sees: the closed loop (`wakesteer demo`, on loopback)
captured off the loopback interface with a raw packet socket, its own DDS domain's RTPS
traffic only. Unsecured, the turbine ids of the states and setpoints travel in plain text (so
the capture sees the farm's data); with `--secure` the same loop sends none of them."""
import os
import socket
import struct
import subprocess
import threading

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ETH_P_ALL = 0x0003
# RTPS's well-known ports of domain d lie in [PB + DG·d, PB + DG·(d+1)), PB = 7400, DG = 250.
PB, DG = 7400, 250


def capture_rtps(domain, stop, packets):
    """Appends the UDP payload of each frame on `lo` to or from domain `domain`'s ports until
    `stop` is set."""
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    sock.bind(("lo", 0))
    sock.settimeout(0.2)
    low, high = PB + DG * domain, PB + DG * (domain + 1)
    try:
        while not stop.is_set():
            try:
                frame = sock.recv(65535)
            except socket.timeout:
                continue
            ip = frame[14:]  # loopback frames carry an all-zero Ethernet header
            if len(ip) < 28 or ip[0] >> 4 != 4 or ip[9] != socket.IPPROTO_UDP:
                continue
            udp = ip[(ip[0] & 0x0F) * 4:]
            src, dst = struct.unpack("!HH", udp[:4])
            if low <= src < high or low <= dst < high:
                packets.append(udp[8:])
    finally:
        sock.close()


def demo_on_the_wire(wakesteer, tmp_path, domain, extra):
    """Runs a two-sim-minute demo in `domain` while capturing; returns the RTPS payloads."""
    try:
        socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL)).close()
    except PermissionError:
        pytest.skip("capturing on loopback needs CAP_NET_RAW (root)")
    stop, packets = threading.Event(), []
    sniffer = threading.Thread(target=capture_rtps, args=(domain, stop, packets))
    sniffer.start()
    try:
        out = subprocess.run(
            [wakesteer, "demo", "--minutes", "2", "--speed", "20",
             "--config", f"{ROOT}/tests/closed_loop/controller.yaml",
             "--plant-config", f"{ROOT}/tests/closed_loop/plant.yaml",
             "-o", str(tmp_path / "rec"), *extra],
            env=dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOCALHOST_ONLY="1"),
            capture_output=True, text=True, timeout=300)
    finally:
        stop.set()
        sniffer.join()
    assert out.returncode == 0, out.stderr[-3000:]
    return packets


def turbine_ids_in(packets):
    return sum(1 for p in packets if p.startswith(b"RTPS") and b"WT01" in p)


def test_the_unsecured_loop_sends_turbine_ids_in_plain_text(tmp_path, wakesteer):
    packets = demo_on_the_wire(wakesteer, tmp_path, 10 + os.getpid() % 30, [])
    print(f"unsecured: {sum(p.startswith(b'RTPS') for p in packets)} RTPS packets, {turbine_ids_in(packets)} with turbine ids")
    assert turbine_ids_in(packets) > 10, f"{len(packets)} RTPS packets, none with turbine ids"


def test_the_secured_loop_sends_no_turbine_id_in_plain_text(tmp_path, wakesteer):
    packets = demo_on_the_wire(wakesteer, tmp_path, 10 + (os.getpid() + 15) % 30, ["--secure"])
    rtps = [p for p in packets if p.startswith(b"RTPS")]
    # Two sim minutes at 10 Hz: over a thousand state and setpoint samples went over the wire.
    assert len(rtps) > 1000, f"only {len(rtps)} RTPS packets captured"
    plain = turbine_ids_in(packets)
    srtps = sum(1 for p in rtps if len(p) > 20 and p[20] == 0x33)
    print(f"secured: {len(rtps)} RTPS packets, {plain} with turbine ids, {srtps} SRTPS")
    assert plain == 0, f"{plain} of {len(rtps)} RTPS packets carry turbine ids in plain text"
    # Encrypted RTPS messages open with SRTPS_PREFIX (submessage id 0x33) after the header.
    assert srtps > len(rtps) // 2
