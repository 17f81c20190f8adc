"""Scopes of the shared (module/session) fixtures: "function" during mutmut's stats pass only.

``make mutate`` runs each mutant with only the tests that exercised the mutated function in
mutmut's stats pass, which attributes every call to the test being run.  A module-scoped
fixture is built once, inside the first test that uses it, so mutmut would credit a design
built by the fixture to that first test alone and skip the other tests that check it.  During
the stats pass (``MUTANT_UNDER_TEST=stats``) these scopes therefore fall back to "function"
(each test builds its own fixtures and is credited with them); everywhere else, including the
mutant runs themselves, they are the usual "module" / "session".
"""

import os


def _shared(scope: str):
    def choose(fixture_name, config) -> str:
        return "function" if os.environ.get("MUTANT_UNDER_TEST") == "stats" else scope

    return choose


MODULE = _shared("module")
SESSION = _shared("session")
