"""Two suites on the default domain of one host: the second is refused, naming the first,
instead of both driving each other's robot (found by hand: two `cableloop run` on domain 0,
the second's driver rejected the first's set-points and the run died in a timeout)."""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cableloop_ros import cli_common
from cableloop_ros.cli_common import UsageError, suite_domain_id
from cableloop_ros.domain_lock import release_domain
from cableloop_ros.suite import DomainLease


def claim_in_child(domain: int) -> str:
    code = ("import sys; from cableloop_ros.domain_lock import claim_domain; "
            f"r = claim_domain({domain}); print(r or 'claimed')")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          check=True, cwd=Path(__file__).resolve().parents[2]).stdout.strip()


def test_a_second_suite_on_the_default_domain_is_refused_naming_the_first(monkeypatch):
    lease = DomainLease()  # a free id stands in for domain 0, which a user may be running on
    domain = lease.domain_id
    monkeypatch.setattr(cli_common, "DEFAULT_DOMAIN", domain)
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    default = argparse.Namespace(domain_id=None)
    try:
        with pytest.raises(UsageError, match=rf"ROS domain {domain} is in use by another cableloop suite "
                                             rf"on this host \(pid {os.getpid()}\).*--domain-id N"):
            suite_domain_id(default)
        # a domain the user names is theirs: no claim, no refusal
        assert suite_domain_id(argparse.Namespace(domain_id=domain)) == domain
        monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
        assert suite_domain_id(default) == domain
        monkeypatch.delenv("ROS_DOMAIN_ID")
    finally:
        lease.release()
    # the first suite has gone: the default domain is free, and now ours against a second process
    assert suite_domain_id(default) == domain
    try:
        said = claim_in_child(domain)
        assert said.startswith(f"ROS domain {domain} is in use") and f"(pid {os.getpid()})" in said, said
    finally:
        release_domain(domain)
    assert claim_in_child(domain) == "claimed"  # released: the next run gets it
