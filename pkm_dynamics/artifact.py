"""The precompiled model artifact on disk: a folder with the generated module and model.json.

Loading never imports SymPy. The folder name carries the structure hash, so a definition whose
structure changed maps to a new folder; loading also re-checks the hash recorded inside and the
module's own checksum, and refuses a stale or damaged artifact with a message.
"""

import hashlib
import importlib.util
import json
import os
from pathlib import Path

from .errors import ArtifactError

MODULE_FILE = "model_functions.py"
MODEL_FILE = "model.json"
# bumped whenever the generated functions or model.json change shape; an artifact of another
# format is regenerated on load (or refused when generation is not allowed)
ARTIFACT_FORMAT = 4     # 4: C evaluator with branch signatures, limits, actuator outputs


def is_current(path):
    """True if ``path`` holds an artifact of this package's format (not an older generator's)."""
    try:
        return json.loads((Path(path) / MODEL_FILE).read_text()).get("artifact_format") == ARTIFACT_FORMAT
    except (OSError, ValueError):
        return False


def cache_dir():
    env = os.environ.get("PKM_DYNAMICS_CACHE")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "pkm_dynamics" / "models"


def artifact_dir(definition, model_dir=None, folded_values_sha=None, parameters=2):
    base = Path(model_dir) if model_dir else cache_dir()
    name = f"{definition.name}-{definition.structure_sha256()[:16]}"
    if parameters != 2:
        name += f"-dynpar{parameters}"
    if folded_values_sha:
        name += f"-folded-{folded_values_sha[:12]}"
    return base / name


def read_artifact(path, definition):
    """(info dict, module) of the artifact at ``path``, checked against ``definition``."""
    path = Path(path)
    regen = f"regenerate with: pkm-dynamics generate {definition.source}"
    try:
        info = json.loads((path / MODEL_FILE).read_text())
        source = (path / info["module"]).read_bytes()
    except (OSError, ValueError, KeyError) as exc:
        raise ArtifactError(f"{path}: no readable model ({exc}); {regen}") from None
    if info.get("artifact_format") != ARTIFACT_FORMAT:
        raise ArtifactError(f"{path}: model of format {info.get('artifact_format', 'unknown')} (pkm_dynamics "
                            f"{info.get('generator_version', '?')}), this version reads format {ARTIFACT_FORMAT}; {regen}")
    want = definition.structure_sha256()
    if info.get("structure_sha256") != want:
        raise ArtifactError(f"{path}: model is stale: generated for structure {info.get('structure_sha256', '?')[:16]}, "
                            f"definition {definition.source} has {want[:16]}; {regen}")
    if hashlib.sha256(source).hexdigest() != info.get("module_sha256"):
        raise ArtifactError(f"{path}: {info['module']} does not match its checksum in {MODEL_FILE} (edited or "
                            f"damaged); {regen}")
    spec = importlib.util.spec_from_file_location(f"pkm_model_{definition.name}_{want[:12]}", path / info["module"])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return info, module
