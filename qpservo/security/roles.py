"""The role table (INTERFACE.md section 4) as data, and the router's access control list.

Each role names the keys (under `qpservo/*/`, so any `--name`) a session holding that
role's certificate may use, by what it does with them:

    put        publish samples on
    serve      declare a queryable on and reply from (config, target, queue, ...)
    subscribe  receive samples of
    get        send queries to (and receive the replies)

The router sees every message twice, as it comes in from a session (ingress) and as it
goes out to one (egress), and checks both against the session's role, default deny:

    ingress  put: put          declare_subscriber: subscribe   query: get    declare_queryable, reply: serve
    egress   put: subscribe    declare_subscriber: put         reply: get    declare_queryable: get   query: serve

(the egress declarations only tell a session that someone listens or answers where it
may send). Beyond the table: `sim` may put `errors` (section 3: a rejected command is
reported there) and `queue` (v2, the service's read-only view of its targets) is served
by `service` and asked by `operator` and `viewer`. Routers peer with the `router` role,
which may do everything.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from qpservo.errors import InvalidConfigError

NAMESPACES = "qpservo/*"


@dataclass(frozen=True)
class Role:
    """What one role may do; keys are relative to a robot's namespace `qpservo/{name}`."""

    name: str
    put: tuple[str, ...] = ()
    serve: tuple[str, ...] = ()
    subscribe: tuple[str, ...] = ()
    get: tuple[str, ...] = ()


CAMERAS = ("camera/*/image", "camera/*/info")
ROLES: dict[str, Role] = {r.name: r for r in (
    Role("sim", put=(*CAMERAS, "joint_state", "sim/truth", "errors"), serve=("camera/*/info", "sim/reset"),
         subscribe=("command/**",)),
    Role("service", put=("command/**", "status", "errors"), serve=("config", "target", "queue"),
         subscribe=(*CAMERAS, "joint_state", "target", "gripper", "stop", "resume"), get=("camera/*/info",)),
    Role("operator", put=("target", "gripper", "stop", "resume"),
         subscribe=("status", "errors", *CAMERAS), get=("target", "config", "queue", "camera/*/info")),
    Role("viewer", subscribe=("status", "errors", *CAMERAS), get=("queue", "camera/*/info")),
    Role("eval", subscribe=("sim/truth", "status", "errors"), get=("sim/reset",)),
)}
ROUTER = "router"
ROLE_NAMES = (ROUTER, *ROLES)
"""Every role `secure init` writes credentials for."""

_FLOWS: dict[str, tuple[tuple[str, str], ...]] = {
    # Role field -> the (flow, message) pairs it allows (module docstring).
    "put": (("ingress", "put"), ("egress", "declare_subscriber")),
    "subscribe": (("ingress", "declare_subscriber"), ("egress", "put")),
    "get": (("ingress", "query"), ("egress", "reply"), ("egress", "declare_queryable")),
    "serve": (("ingress", "declare_queryable"), ("ingress", "reply"), ("egress", "query")),
}
_ALL_MESSAGES = ("put", "delete", "declare_subscriber", "query", "reply", "declare_queryable",
                 "liveliness_token", "liveliness_query", "declare_liveliness_subscriber")


def check_role(name: str) -> str:
    """`name` when it is a role of the table (or `router`)."""
    if name not in ROLE_NAMES:
        raise InvalidConfigError(f"--role must be one of {', '.join(ROLE_NAMES)}, got {name!r}")
    return name


def access_control() -> dict[str, Any]:
    """Zenoh's `access_control` section enforcing the table by certificate common name."""
    rules: list[dict[str, Any]] = [{
        "id": "router-peers", "permission": "allow", "flows": ["ingress", "egress"],
        "messages": list(_ALL_MESSAGES), "key_exprs": ["**"],
    }]
    policies = [{"id": "router", "rules": ["router-peers"], "subjects": [ROUTER]}]
    for role in ROLES.values():
        ids = []
        for field, pairs in _FLOWS.items():
            keys = [f"{NAMESPACES}/{key}" for key in getattr(role, field)]
            for flow, message in pairs if keys else ():
                rule_id = f"{role.name}-{field}-{flow}-{message}"
                rules.append({"id": rule_id, "permission": "allow", "flows": [flow], "messages": [message],
                              "key_exprs": keys})
                ids.append(rule_id)
        policies.append({"id": role.name, "rules": ids, "subjects": [role.name]})
    subjects = [{"id": name, "cert_common_names": [name]} for name in ROLE_NAMES]
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}
