"""Offline regeneration for the node: validate the request, run the symbolic generation in a
separate process (``python -m pkm_dynamics generate ... --json``), load the result.

Nothing here runs SymPy in the node's process, and request text is only ever parsed by the
library's safe definition loader (no eval/sympify)."""
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

MAX_DEFINITION_BYTES = 1 << 20
GENERATION_TIMEOUT = 1800.0


class RegenError(Exception):
    pass


def _check_robot_arg(robot):
    if not robot:
        raise RegenError('either robot or definition_yaml is required')
    if robot.startswith('-'):
        raise RegenError(f'robot {robot!r}: must not start with "-"')
    if any(c in robot for c in '\n\r\0') or len(robot) > 4096:
        raise RegenError('robot: control characters or too long')


def prepare(robot, definition_yaml, request_dir):
    """Validate the request; return the absolute Path of the definition file to generate."""
    from pkm_dynamics import DefinitionError
    from pkm_dynamics.definition import load_definition, load_definition_text, resolve_robot
    if definition_yaml:
        raw = definition_yaml.encode('utf-8', 'surrogatepass')
        if len(raw) > MAX_DEFINITION_BYTES:
            raise RegenError(f'definition_yaml: larger than {MAX_DEFINITION_BYTES} bytes')
        try:
            definition = load_definition_text(definition_yaml, source='<request>')
        except DefinitionError as exc:
            raise RegenError(f'invalid definition: {exc}') from None
        digest = hashlib.sha256(raw).hexdigest()
        d = Path(request_dir)
        d.mkdir(parents=True, exist_ok=True)
        path = d / f'{definition.name}-{digest[:16]}.yaml'
        tmp = path.with_suffix('.tmp')
        tmp.write_bytes(raw)
        os.replace(tmp, path)
        return path.resolve()
    _check_robot_arg(robot)
    try:
        path = Path(resolve_robot(robot)).resolve()
        load_definition(path)
    except DefinitionError as exc:
        raise RegenError(f'invalid definition: {exc}') from None
    return path


def generate(path, model_dir='', timeout=GENERATION_TIMEOUT):
    """Run the generator in a child process; return its JSON summary (dict)."""
    import pkm_dynamics
    cmd = [sys.executable, '-m', 'pkm_dynamics', 'generate', str(path), '--json']
    if model_dir:
        cmd += ['--model-dir', str(model_dir)]
    env = dict(os.environ)
    src = str(Path(pkm_dynamics.__file__).resolve().parent.parent)
    env['PYTHONPATH'] = src + (os.pathsep + env['PYTHONPATH'] if env.get('PYTHONPATH') else '')
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env,
                              stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        raise RegenError(f'generation timed out after {timeout:.0f} s') from None
    except OSError as exc:
        raise RegenError(f'cannot start the generator: {exc}') from None
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
        raise RegenError(f'generation failed (exit {proc.returncode}): '
                         f'{lines[-1] if lines else "no message"}')
    lines = [ln for ln in proc.stdout.strip().splitlines() if ln.strip()]
    try:
        out = json.loads(lines[-1])
        out['model_path'], out['definition_sha256']
    except (IndexError, ValueError, KeyError, TypeError):
        raise RegenError(f'generator printed no JSON summary: {proc.stdout[-200:]!r}') from None
    return out


def load(path, model_dir=''):
    """Load the freshly generated model in-process without ever generating here."""
    from pkm_dynamics import load_model
    return load_model(str(path), model_dir=model_dir or None, generate=False)
