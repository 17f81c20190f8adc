"""dostudy.synthesis's lazy attributes (the optional Riccati modules) in a fresh interpreter.

A fresh process matters: the defect (a recursion in the package ``__getattr__`` while
``riccati_discrete`` was not yet imported) did not show once another test had imported it.
"""

import subprocess
import sys

CODE = """
import dostudy.synthesis as s
assert getattr(s, "__wrapped__", None) is None          # doctest's probe: no import, no recursion
assert s.riccati_discrete.__name__ == "dostudy.synthesis.riccati_discrete"
assert callable(s.riccati_hinfsyn_discrete) and callable(s.riccati_hinfsyn)
try:
    s.no_such_name
except AttributeError as exc:
    assert "no_such_name" in str(exc)
else:
    raise SystemExit("no AttributeError")
print("ok")
"""


def test_lazy_riccati_attributes_in_a_fresh_interpreter():
    proc = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "ok"
