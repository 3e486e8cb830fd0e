"""The command line's output piped into a reader that stops early (``spintether list -v |
head -1``): no traceback and no error message, exit status 0."""

from __future__ import annotations

import subprocess
import sys


def test_a_closed_pipe_ends_the_command_quietly():
    """The reader takes one line and closes the pipe; the command's stderr stays empty."""
    proc = subprocess.Popen([sys.executable, "-m", "spintether_fmu", "list", "-v"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = proc.stdout.readline()
    proc.stdout.close()                           # the reader goes away
    err = proc.stderr.read().decode()
    rc = proc.wait(timeout=120)
    assert first and rc == 0 and err == "", (rc, err)
