"""Shared fixtures of the YADE scene tests."""
import os
import sys

import pytest


@pytest.fixture
def O():
    """A reset YADE scene (ellipack loaded)."""
    import ellipack
    ellipack.load()      # boots YADE, registers the classes
    from yade import O as omega
    omega.reset()
    yield omega
    omega.reset()


def pytest_report_header(config):
    return 'python %s' % sys.executable
