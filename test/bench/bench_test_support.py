"""What the bench helper scripts' tests share: a failed check ends the test
with one line, and each test runs in a temporary folder it removes."""

import contextlib
import shutil
import sys
import tempfile


def check(cond, what):
    if not cond:
        print('FAIL: ' + what)
        sys.exit(1)


@contextlib.contextmanager
def temporary_root(prefix):
    root = tempfile.mkdtemp(prefix=prefix)
    try:
        yield root
    finally:
        shutil.rmtree(root, ignore_errors=True)
