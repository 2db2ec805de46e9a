"""The keystore against an independent DDS Security implementation: Debian's Cyclone DDS C
library (`cyclonedds-dev` 0.10.2, built with the security plugins, which PyPI's wheel lacks)
loads `wakesteer keystore` enclaves. The peer is tests/interop/secure_peer.c, a plant built
here with Cyclone's idlc from tests/interop's IDL; unsecured, it steers with the controller. The test installs the Debian packages when
they are missing (as tests/slurm/run.sh does Slurm's) and fails, never skips, when it cannot.

Cyclone 0.10.2 and rustdds 0.15.1 do not complete the authentication handshake with each
other (docs/ros.md, "Security"), so no secured loop runs across them here."""
import os
import shutil
import subprocess

import pytest

from test_dds_interop import CYCLONE_XML, IDS, ROOT, controller_config, keystore, wakesteer_node

INTEROP = os.path.join(ROOT, "tests", "interop")
# Debian keeps the security plugins out of the loader's path.
PLUGINS = "/usr/lib/x86_64-linux-gnu/libddsc0debian"


@pytest.fixture(scope="module")
def secure_peer(tmp_path_factory):
    """The C peer, built against Debian's Cyclone DDS."""
    if not (shutil.which("idlc") and os.path.exists("/usr/include/dds/dds.h")):
        if os.geteuid() != 0:
            pytest.fail("Cyclone DDS (cyclonedds-dev, cyclonedds-tools) is not installed and this is not root")
        install = subprocess.run(
            "apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq cyclonedds-dev cyclonedds-tools",
            shell=True, capture_output=True, text=True)
        assert install.returncode == 0, f"apt-get could not install Cyclone DDS:\n{install.stderr[-2000:]}"
    assert os.path.exists(os.path.join(PLUGINS, "libdds_security_auth.so")), f"no security plugins in {PLUGINS}"
    build = tmp_path_factory.mktemp("secure_peer")
    subprocess.run(["idlc", os.path.join(INTEROP, "wakesteer_msgs.idl")], cwd=build, check=True)
    subprocess.run(["cc", "-O1", "-Wall", "-Werror", "-I.", "-o", "secure_peer",
                    os.path.join(INTEROP, "secure_peer.c"), "wakesteer_msgs.c", "-lddsc", "-lm"],
                   cwd=build, check=True)
    return build / "secure_peer"


def security_config(path, enclave):
    """Cyclone's DDS Security settings for the SROS2 enclave's files; the peer reads them over
    the loopback configuration shared/reference/cyclone_lo.xml."""
    def file(name):
        return f"file:{enclave}/{name}"
    path.write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <Security>
      <Authentication>
        <Library path="dds_security_auth" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>{file("identity_ca.cert.pem")}</IdentityCA>
        <IdentityCertificate>{file("cert.pem")}</IdentityCertificate>
        <PrivateKey>{file("key.pem")}</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="dds_security_ac" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>{file("permissions_ca.cert.pem")}</PermissionsCA>
        <Governance>{file("governance.p7s")}</Governance>
        <Permissions>{file("permissions.p7s")}</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="dds_security_crypto" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
""")
    return path


def run_peer(peer, domain, seconds, steering, security=None):
    """The C peer on loopback, secured with the settings file `security` if given."""
    uri = f"file://{CYCLONE_XML}" + (f",file://{security}" if security else "")
    env = dict(os.environ, CYCLONEDDS_URI=uri, LD_LIBRARY_PATH=PLUGINS)
    return subprocess.run([str(peer), str(domain), str(seconds), str(steering)], env=env,
                          capture_output=True, text=True, timeout=seconds + 30)


def test_the_c_peer_steers_with_an_unsecured_controller(tmp_path, wakesteer, secure_peer):
    """Without security the C plant and the controller understand each other: its types are
    the contract's. The controller steers on its wind and states, it reads the setpoints."""
    domain = 40 + (os.getpid() + 44) % 150
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOCALHOST_ONLY="1", WAKESTEER_LOG="warn,rustdds=error")
    with wakesteer_node(wakesteer, tmp_path / "node.log", ["run", "--config", str(controller_config(tmp_path))], env):
        peer = run_peer(secure_peer, domain, 45, 2)
    assert peer.returncode == 0, peer.stdout + peer.stderr + (tmp_path / "node.log").read_text()[-3000:]
    setpoints = [line.split() for line in peer.stdout.splitlines() if line.startswith("setpoints")]
    assert all(int(n) == len(IDS) and float(most) <= 25.0 for _, n, most in setpoints), setpoints
    assert sum(float(most) > 0.0 for _, _, most in setpoints) >= 2, setpoints


def test_cyclone_accepts_the_keystores_plant_enclave(tmp_path, wakesteer, secure_peer):
    """Cyclone's own security plugins verify the keystore: the identity CA's certificate
    chain, and the governance and permissions signed as S/MIME by the permissions CA. With
    the plant's enclave every entity of the plant is permitted; alone on its domain the peer
    runs until its time is up (exit 1: no setpoints), refusing nothing."""
    keys = keystore(tmp_path, wakesteer, "/wakesteer/plant")
    security = security_config(tmp_path / "security.xml", keys / "enclaves" / "wakesteer" / "plant")
    peer = run_peer(secure_peer, 40 + (os.getpid() + 55) % 150, 3, 1, security)
    assert peer.returncode == 1, peer.stdout + peer.stderr
    assert "refused" not in peer.stdout and "rror" not in peer.stderr, peer.stdout + peer.stderr


def test_cyclone_refuses_a_plant_the_permissions_do_not_allow(tmp_path, wakesteer, secure_peer):
    """Cyclone's own access control reads the keystore's permissions: with the controller's
    enclave, which may not publish wind, the peer cannot create its wind writer."""
    keys = keystore(tmp_path, wakesteer, "/wakesteer/controller")
    security = security_config(tmp_path / "security.xml", keys / "enclaves" / "wakesteer" / "controller")
    peer = run_peer(secure_peer, 40 + (os.getpid() + 66) % 150, 5, 1, security)
    assert peer.returncode == 2, peer.stdout + peer.stderr
    assert "refused wind writer" in peer.stdout, peer.stdout + peer.stderr
