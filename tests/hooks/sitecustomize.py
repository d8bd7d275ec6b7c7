"""Start-up of the processes the tests start (tests/conftest.py puts this folder on PYTHONPATH):
nothing, unless ROTCLI_TEST_CRASH is set (tests/hooks/rotcli_crash_hook.py)."""

import os

if os.environ.get("ROTCLI_TEST_CRASH"):
    import rotcli_crash_hook

    rotcli_crash_hook.install()
