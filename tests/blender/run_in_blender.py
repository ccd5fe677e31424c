"""Run the Blender suite inside a real Blender:
    blender --background --factory-startup --python-exit-code 1 --python tests/blender/run_in_blender.py
Blender's Python needs pytest (Debian: python3-pytest)."""

import os
import sys
from pathlib import Path

import pytest

os.environ["FOOTPLANT_IN_BLENDER"] = "1"
here = Path(__file__).resolve().parent
sys.path.insert(0, str(here))
code = pytest.main(["-q", "-p", "no:cacheprovider", "--rootdir", str(here), str(here)])
if code not in (0, 5):
    raise SystemExit(f"pytest failed with status {code}")
