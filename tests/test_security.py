"""`qpservo secure init`, the loopback-only defaults and mutual TLS at a real router.

The router is a real `qpservo router --secure` process on a free loopback port; every
refused session is refused by it (the TLS handshake), not by a check of ours.
"""

from __future__ import annotations

import datetime as dt
import json
import stat
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh
from cryptography import x509
from cryptography.x509.oid import NameOID

from qpservo.errors import InvalidConfigError
from qpservo.security.certificates import Issued, Validity, issue, make_ca, write_issued
from qpservo.security.credentials import SecureDir
from qpservo.security.init import write_credentials
from qpservo.security.roles import ROLE_NAMES, ROLES, access_control
from qpservo.transport import free_loopback_endpoint, make_config, open_client
from qpservo_clients.cli import main
from qpservo_clients.launch import Stack, wait_for_router


def _certificate(path: Path) -> x509.Certificate:
    return x509.load_pem_x509_certificate(path.read_bytes())


def test_init_writes_a_ca_and_each_roles_certificate_key_and_config(tmp_path: Path) -> None:
    folder = tmp_path / "creds"
    assert main(["secure", "init", str(folder), "--host", "robot.lan", "--host", "10.1.2.3", "--days", "30"]) == 0
    secure = SecureDir(folder)
    ca = _certificate(secure.ca)
    for role in ROLE_NAMES:
        cert = _certificate(secure.certificate(role))
        assert cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == role
        assert cert.issuer == ca.subject
        cert.verify_directly_issued_by(ca)
        lifetime = cert.not_valid_after_utc - cert.not_valid_before_utc
        assert dt.timedelta(days=29.9) < lifetime < dt.timedelta(days=30.1)
        assert stat.S_IMODE(secure.key(role).stat().st_mode) == 0o600
        conf = zenoh.Config.from_file(str(secure.config(role)))  # a standard Zenoh configuration
        assert json.loads(conf.get_json("transport/link/tls/enable_mtls")) is True
        assert json.loads(conf.get_json("connect/endpoints")) == []  # endpoints are added by --connect/--listen
    names = _certificate(secure.certificate("router")).extensions.get_extension_for_class(x509.SubjectAlternativeName)
    assert set(names.value.get_values_for_type(x509.DNSName)) == {"localhost", "robot.lan"}
    assert {str(ip) for ip in names.value.get_values_for_type(x509.IPAddress)} == {"127.0.0.1", "10.1.2.3"}
    assert json.loads(zenoh.Config.from_file(str(secure.config("router"))).get_json("access_control/enabled"))
    assert stat.S_IMODE(secure.token_path.stat().st_mode) == 0o600
    assert len(secure.operator_token()) >= 24
    key_before = secure.key("operator").read_bytes()
    assert main(["secure", "init", str(folder)]) == 2  # refuses to overwrite
    assert secure.key("operator").read_bytes() == key_before
    assert main(["secure", "init", str(folder), "--force"]) == 0
    assert secure.key("operator").read_bytes() != key_before


def test_the_access_list_denies_by_default_and_grants_only_the_table() -> None:
    acl = access_control()
    assert acl["enabled"] is True and acl["default_permission"] == "deny"
    assert {s["id"] for s in acl["subjects"]} == set(ROLE_NAMES)
    rules = {r["id"]: r for r in acl["rules"]}
    viewer = next(p for p in acl["policies"] if p["subjects"] == ["viewer"])
    viewer_ingress = [rules[i] for i in viewer["rules"] if rules[i]["flows"] == ["ingress"]]
    assert {m for r in viewer_ingress for m in r["messages"]} == {"declare_subscriber", "query"}  # never a put
    sim_puts = [k for i in next(p for p in acl["policies"] if p["subjects"] == ["sim"])["rules"]
                if rules[i]["flows"] == ["ingress"] and rules[i]["messages"] == ["put"] for k in rules[i]["key_exprs"]]
    assert not [k for k in sim_puts if "command" in k]
    assert ROLES["operator"].put == ("target", "gripper", "stop", "resume")


def test_without_secure_the_router_listens_on_loopback_only() -> None:
    assert main(["router", "--listen", "tcp/0.0.0.0:7447"]) == 2
    assert main(["router", "--listen", "tcp/127.0.0.1:7447", "--listen", "tcp/[::]:7447"]) == 2
    assert main(["ui", "--bind", "0.0.0.0", "--port", "0"]) == 2


def test_a_secure_session_accepts_only_tls_endpoints(tmp_path: Path) -> None:
    secure = write_credentials(tmp_path, [], Validity.days_from_now(1))
    with pytest.raises(InvalidConfigError, match="tls/HOST:PORT"):
        make_config("client", connect=["tcp/127.0.0.1:7447"], identity=secure.identity("operator"))
    conf = make_config("client", identity=secure.identity("operator"))
    assert json.loads(conf.get_json("connect/endpoints")) == ["tls/127.0.0.1:7447"]
    with pytest.raises(InvalidConfigError, match="secure init"):
        SecureDir(tmp_path / "nowhere").identity("viewer")


@pytest.fixture
def secure_stack(tmp_path: Path) -> Iterator[tuple[Stack, Issued]]:
    """A `qpservo router --secure` on a free loopback port, and the CA that signed its credentials."""
    ca = make_ca(Validity.days_from_now(2))
    secure = write_credentials(tmp_path / "creds", [], Validity.days_from_now(1), ca=ca)
    with Stack(secure=secure) as stack:
        yield stack, ca


def _tls_client(endpoint: str, ca: Path, certificate: Path | None = None, key: Path | None = None) -> zenoh.Config:
    conf = make_config("client", connect=[endpoint])
    tls = "transport/link/tls"
    conf.insert_json5(f"{tls}/root_ca_certificate", json.dumps(str(ca)))
    if certificate is not None and key is not None:
        conf.insert_json5(f"{tls}/connect_certificate", json.dumps(str(certificate)))
        conf.insert_json5(f"{tls}/connect_private_key", json.dumps(str(key)))
        conf.insert_json5(f"{tls}/enable_mtls", "true")
    return conf


def _refused(conf: zenoh.Config) -> bool:
    try:
        zenoh.open(conf).close()
    except Exception:  # zenoh's ZError: the router closed the handshake
        return True
    return False


def test_the_router_refuses_sessions_without_a_valid_certificate_of_its_ca(
        secure_stack: tuple[Stack, Issued], tmp_path: Path) -> None:
    stack, ca = secure_stack
    assert stack.secure is not None
    secure, endpoint = stack.secure, stack.endpoint
    open_client([endpoint], identity=secure.identity("viewer")).close()  # the control: a valid one opens
    # no certificate at all (TLS, trusting the CA)
    assert _refused(_tls_client(endpoint, secure.ca))
    # plain TCP to a TLS port
    assert _refused(make_config("client", connect=[endpoint.replace("tls/", "tcp/")]))
    # a certificate from another CA, with that CA's own configuration
    other = write_credentials(tmp_path / "other", [], Validity.days_from_now(1))
    with pytest.raises(InvalidConfigError, match="as role operator"):
        open_client([endpoint], identity=other.identity("operator"))
    assert _refused(_tls_client(endpoint, secure.ca, other.certificate("operator"), other.key("operator")))
    # expired, though signed by the right CA
    now = dt.datetime.now(dt.UTC)
    expired = issue(ca, "operator", ["operator"], Validity(now - dt.timedelta(days=3), now - dt.timedelta(days=1)))
    write_issued(expired, tmp_path / "expired.crt", tmp_path / "expired.key")
    assert _refused(_tls_client(endpoint, secure.ca, tmp_path / "expired.crt", tmp_path / "expired.key"))
    # not yet valid either
    later = issue(ca, "operator", ["operator"], Validity(now + dt.timedelta(days=1), now + dt.timedelta(days=2)))
    write_issued(later, tmp_path / "later.crt", tmp_path / "later.key")
    assert _refused(_tls_client(endpoint, secure.ca, tmp_path / "later.crt", tmp_path / "later.key"))
    # the same good certificate through the helper still opens (the refusals were about the certificates)
    valid = issue(ca, "operator", ["operator"], Validity.days_from_now(1))
    write_issued(valid, tmp_path / "valid.crt", tmp_path / "valid.key")
    assert not _refused(_tls_client(endpoint, secure.ca, tmp_path / "valid.crt", tmp_path / "valid.key"))


def test_routers_peer_with_their_certificates_and_each_applies_the_table(
        secure_stack: tuple[Stack, Issued]) -> None:
    """A second `qpservo router --secure --connect` joins the first; a target put by the
    operator on one reaches a service-role subscriber on the other; the viewer's does not."""
    stack, _ = secure_stack
    assert stack.secure is not None
    other = free_loopback_endpoint("tls")
    stack.start("router2", ["router", "--listen", other, "--connect", stack.endpoint], connect=False)
    wait_for_router(other, identity=stack.secure.identity("viewer"))
    heard: list[bytes] = []
    service = open_client([stack.endpoint], identity=stack.secure.identity("service"))
    operator = open_client([other], identity=stack.secure.identity("operator"))
    viewer = open_client([other], identity=stack.secure.identity("viewer"))
    try:
        service.declare_subscriber("qpservo/panda/target", lambda s: heard.append(s.payload.to_bytes()))
        deadline = time.monotonic() + 10
        while not heard and time.monotonic() < deadline:  # until the subscription crossed both routers
            viewer.put("qpservo/panda/target", b'{"from": "viewer"}')
            operator.put("qpservo/panda/target", b'{"from": "operator"}')
            time.sleep(0.1)
        time.sleep(0.3)
        assert heard and set(heard) == {b'{"from": "operator"}'}
    finally:
        for session in (service, operator, viewer):
            session.close()
