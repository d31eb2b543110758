"""Shared fixtures: one headless device for the whole run (on llvmpipe in CI),
and a folder for images written when a comparison fails."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from demoengine.gpu import Device, FullscreenPass, RenderTarget

ARTIFACTS = Path(__file__).resolve().parent.parent / "test-output"


@pytest.fixture(scope="session")
def device():
    """A headless OpenGL device. Creation failing is a test failure, not a skip:
    the suite exists to check rendering."""
    dev = Device.headless()
    yield dev
    dev.release()


@pytest.fixture
def renderer(device):
    """A renderer on the shared device, released after the test."""
    from demoengine.render import Renderer
    made = Renderer(device)
    yield made
    made.release()


@pytest.hookimpl(tryfirst=True)
def pytest_fixture_setup(fixturedef, request):
    """Make the shared device current before any fixture that uses it is set
    up: a test that made a device of its own (the command line does) leaves
    that context current, and a module's fixture (a demo built on the shared
    device) is set up before the test's own fixtures make it current again.
    Checking once a module missed it when the module's first test did not
    use the device and a later one built the demo."""
    if "device" in fixturedef.argnames:
        request.getfixturevalue("device").make_current()


@pytest.fixture(autouse=True)
def no_gl_errors(request):
    """Fail any test that leaves an OpenGL error behind. Tests that make
    devices of their own leave another context current, so each test using
    the shared device makes it current first."""
    if "device" in request.fixturenames:
        request.getfixturevalue("device").make_current()
    yield
    if "device" in request.fixturenames:
        dev = request.getfixturevalue("device")
        assert dev.gl_error() is None, "the test left a GL error set"


@pytest.fixture
def artifacts(request) -> Path:
    """A folder for this test's failure images."""
    folder = ARTIFACTS / request.node.name
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def fragment_pass(device: Device, body: str, defines=None) -> FullscreenPass:
    """A full-screen pass from fragment source text, registered under a name
    derived from the text so that tests never collide."""
    name = "test/" + hashlib.sha1(body.encode()).hexdigest()[:12] + ".frag.glsl"
    device.shaders.add_source(name, body)
    return FullscreenPass(device, name, defines=defines)


def run_fragment(device: Device, body: str, size=(1, 1), *, textures=None, params=None, defines=None,
                 fmt: str = "rgba32f") -> np.ndarray:
    """Run a fragment program over a float target and read it back (top row first)."""
    target = RenderTarget(device, size, color=(fmt,), depth=None)
    try:
        target.clear()
        fragment_pass(device, body, defines).draw(target, textures=textures, params=params)
        return target.read()
    finally:
        target.release()
