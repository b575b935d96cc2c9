"""Shared helpers of the compdisp Python tests (run by CTest with
PYTHONPATH=build/python and COMPDISP_CLI=the compdisp binary)."""
import json
import os
import subprocess

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLES = os.path.join(REPO, "examples")


def cli(*args, check=True):
    """Runs the compdisp CLI; returns the completed process."""
    exe = os.environ.get("COMPDISP_CLI")
    if not exe:
        pytest.skip("COMPDISP_CLI not set (run through CTest)")
    r = subprocess.run([exe, "-q", *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"compdisp {' '.join(map(str, args))} failed ({r.returncode}): {r.stderr}")
    return r


def cli_json(*args):
    return json.loads(cli(*args).stdout)
