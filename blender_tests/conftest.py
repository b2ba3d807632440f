"""bpy runs in-process: every test starts from factory settings (through the
harness helpers) with the add-on registered from this checkout."""
import pytest

import harness


@pytest.fixture
def scene():
    """The factory startup scene with a black world at 96x54 pixels."""
    return harness.factory_scene()
