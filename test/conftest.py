"""Shared fixtures of the library tests (structure, runtime errors, artifact, CLI).

- ``models``: a session-wide dict robot name -> Model, each of config/robots/*.yaml loaded once
  (generated into $PKM_DYNAMICS_CACHE on first use).
- ``fresh_model``: ``fresh_model(name, **load_model_options)``, a newly loaded Model with its own IK
  warm start, for tests that provoke errors or change model state.
- ``robot_copy``: a temporary copy of a robot definition, optionally with text replacements.
- ``model_dir_copy``: a temporary model dir holding a copy of a model's artifact (to damage it).

Test modules do not import from this file (test/ros has a conftest module of the same name);
constants they need are defined in each module.
"""

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
ROBOTS_DIR = REPO / "config" / "robots"
ROBOTS = sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))

# Tests (and the CLI subprocesses they start, which inherit the environment) never write models
# to the user's home cache.
os.environ.setdefault("PKM_DYNAMICS_CACHE", str(REPO / ".cache" / "models"))


def _robot_path(name):
    return ROBOTS_DIR / f"{name}.yaml"


@pytest.fixture(scope="session")
def models():
    """{robot name: Model} for every definition in config/robots, loaded once per session."""
    from pkm_dynamics import load_model

    return {name: load_model(_robot_path(name)) for name in ROBOTS}


@pytest.fixture()
def fresh_model():
    """Called with ``(name, **kw)``: a newly loaded Model (own warm start; cached artifact)."""
    from pkm_dynamics import load_model

    def make(name, **kw):
        return load_model(_robot_path(name), **kw)

    return make


@pytest.fixture()
def robot_copy(tmp_path):
    """Called with ``(name, replace={old: new}, filename=None)`` -> Path of an edited temporary copy.

    Every ``old`` must occur in the file (a replacement that silently does nothing would make a
    test vacuous); each is replaced once.
    """

    def make(name, replace=None, filename=None):
        text = _robot_path(name).read_text()
        for old, new in (replace or {}).items():
            assert old in text, f"{old!r} not in {name}.yaml"
            text = text.replace(old, new, 1)
        folder = tmp_path / "robots"
        folder.mkdir(exist_ok=True)
        out = folder / (filename or f"{name}.yaml")
        out.write_text(text)
        return out

    return make


@pytest.fixture()
def model_dir_copy(tmp_path):
    """Called with ``model`` -> a temporary model dir holding a copy of ``model``'s artifact."""

    def make(model):
        base = tmp_path / "models"
        base.mkdir(exist_ok=True)
        shutil.copytree(model.model_path, base / model.model_path.name)
        return base

    return make
