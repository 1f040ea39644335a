"""The pytest plugin fails a test in which a node published an internal ERROR (a bug that
``@guarded`` caught to keep the node alive), so the bug cannot pass unnoticed (style.md)."""
from __future__ import annotations

import subprocess
import sys

INNER = '''
def test_a_bug_in_a_callback(cableloop_suite):
    mon = cableloop_suite.suite["monitor"]
    mon.tracking.update = lambda *a, **k: 1 / 0  # a bug in a callback
    cableloop_suite.advance(0.02)  # the node survives it...
    assert mon.internal_errors

def test_no_bug(cableloop_suite):
    cableloop_suite.advance(0.02)
'''


def test_a_test_whose_node_had_an_internal_error_fails_at_teardown(tmp_path):
    (tmp_path / "test_inner.py").write_text(INNER)
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_inner.py"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    text = out.stdout + out.stderr
    assert out.returncode == 1, text
    assert "2 passed" in text and "1 error" in text  # ...its body passes, but the test errors at teardown
    assert "ERROR at teardown of test_a_bug_in_a_callback" in text
    assert "internal ERROR" in text and "ZeroDivisionError" in text
