"""Offline regeneration for the node: validate the request, run the symbolic generation in a
separate process (``python -m pkm_dynamics generate ... --json``), load the result.

Nothing here runs SymPy in the node's process, and request text is only ever parsed by the
library's safe definition loader (no eval/sympify). A path is accepted only inside the allowed
folders (``definition_dirs``), a definition over 1 MB is refused before it is read, the child runs
with an address-space limit and a timeout and can be cancelled (SIGTERM of the node), and no
error message quotes file contents (library messages are bounded, here they are cut again)."""
import hashlib
import json
import os
from pathlib import Path
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import pkm_dynamics
from pkm_dynamics import DefinitionError, load_model
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.definition.load import load_definition, load_definition_text, resolve_robot
from pkm_dynamics.ros.convert import bounded

MAX_DEFINITION_BYTES = 1 << 20
GENERATION_TIMEOUT = 300.0
MEMORY_LIMIT = 1 << 30


class RegenError(PkmDynamicsError):
    """A refused or failed regeneration; ``status`` is a RegenerateModel constant name."""

    reason = 'regeneration'

    def __init__(self, message, status='FAILED'):
        super().__init__(bounded(message, 400))
        self.status = status


def _check_robot_arg(robot):
    if not robot:
        raise RegenError('either robot or definition_yaml is required', 'REFUSED')
    if robot.startswith('-'):
        raise RegenError(f'robot {robot[:40]!r}: must not start with "-"', 'REFUSED')
    if any(c in robot for c in '\n\r\0') or len(robot) > 4096:
        raise RegenError('robot: control characters or too long', 'REFUSED')


def _inside(path, dirs):
    for d in dirs:
        try:
            path.relative_to(Path(d).resolve())
            return True
        except ValueError:
            continue
    return False


def _confined(robot, allowed_dirs):
    """The definition file of ``robot`` (a name or a path), only inside ``allowed_dirs`` and only
    if it is small enough; nothing of the file is read before these checks."""
    try:
        path = Path(resolve_robot(robot)).resolve()
    except DefinitionError:
        raise RegenError(f'robot {robot[:80]!r}: no such robot or definition file', 'REFUSED') \
            from None
    if not _inside(path, allowed_dirs):
        raise RegenError(f'robot {robot[:80]!r}: not inside definition_dirs', 'REFUSED')
    if not path.is_file():
        raise RegenError(f'robot {robot[:80]!r}: not a file', 'REFUSED')
    if path.stat().st_size > MAX_DEFINITION_BYTES:
        raise RegenError(f'robot {robot[:80]!r}: larger than {MAX_DEFINITION_BYTES} bytes', 'REFUSED')
    return path


def prepare(robot, definition_yaml, request_dir, allowed_dirs=()):
    """Validate the request; return the absolute Path of the definition file to generate."""
    if definition_yaml:
        raw = definition_yaml.encode('utf-8', 'surrogatepass')
        if len(raw) > MAX_DEFINITION_BYTES:
            raise RegenError(f'definition_yaml: larger than {MAX_DEFINITION_BYTES} bytes', 'REFUSED')
        try:
            definition = load_definition_text(definition_yaml, source='<request>')
        except DefinitionError as exc:
            raise RegenError(f'invalid definition: {exc}', 'INVALID_DEFINITION') from None
        digest = hashlib.sha256(raw).hexdigest()
        d = Path(request_dir)
        d.mkdir(parents=True, exist_ok=True)
        path = d / f'{definition.name}-{digest[:16]}.yaml'
        tmp = path.with_suffix('.tmp')
        tmp.write_bytes(raw)
        os.replace(tmp, path)
        return path.resolve()
    _check_robot_arg(robot)
    path = _confined(robot, allowed_dirs)
    try:
        load_definition(path)
    except DefinitionError as exc:      # a file's text never goes into the reply: key paths only
        raise RegenError(f'invalid definition {path.name}: problems at {_key_paths(exc)}',
                         'INVALID_DEFINITION') from None
    return path


def _key_paths(exc, limit=5):
    keys = [str(p).split(':', 1)[0].strip()[:60] for p in getattr(exc, 'problems', [])]
    more = f' and {len(keys) - limit} more' if len(keys) > limit else ''
    return (', '.join(keys[:limit]) or '<top>') + more


def _limits(memory_bytes):
    def apply():                      # in the child, before exec: address space, own group
        resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
        os.setsid()
    return apply


def _kill(proc):
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except OSError:
        proc.kill()
    proc.wait()


def _run_child(cmd, env, timeout, memory_bytes, cancel):
    """(returncode, stdout, stderr) of the generator; killed on timeout or when ``cancel`` is set."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, stdin=subprocess.DEVNULL,
                            preexec_fn=_limits(int(memory_bytes)))
    end = time.monotonic() + timeout
    while True:
        try:
            out, err = proc.communicate(timeout=0.1)
            return proc.returncode, out, err
        except subprocess.TimeoutExpired:
            pass
        if cancel is not None and cancel.is_set():
            _kill(proc)
            raise RegenError('regeneration cancelled (the node is stopping)', 'FAILED')
        if time.monotonic() > end:
            _kill(proc)
            raise RegenError(f'generation timed out after {timeout:.0f} s (killed)', 'TIMEOUT')


def generate(path, model_dir='', timeout=GENERATION_TIMEOUT, memory_bytes=MEMORY_LIMIT, cancel=None):
    """Run the generator in a limited child process; return its JSON summary (dict)."""
    cmd = [sys.executable, '-m', 'pkm_dynamics', 'generate', str(path), '--json']
    if model_dir:
        cmd += ['--model-dir', str(model_dir)]
    env = dict(os.environ)
    src = str(Path(pkm_dynamics.__file__).resolve().parent.parent)
    env['PYTHONPATH'] = src + (os.pathsep + env['PYTHONPATH'] if env.get('PYTHONPATH') else '')
    try:
        code, stdout, stderr = _run_child(cmd, env, timeout, memory_bytes, cancel)
    except OSError as exc:
        raise RegenError(f'cannot start the generator: {exc}') from None
    if code != 0:
        lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
        what = 'out of memory (limit reached)' if 'MemoryError' in stderr else \
            (lines[-1] if lines else 'no message')
        raise RegenError(f'generation failed (exit {code}): {bounded(what, 300)}')
    lines = [ln for ln in stdout.strip().splitlines() if ln.strip()]
    try:
        out = json.loads(lines[-1])
        out['model_path'], out['definition_sha256']
    except (IndexError, ValueError, KeyError, TypeError):
        raise RegenError('generator printed no JSON summary') from None
    return out


def load(path, model_dir=''):
    """Load the freshly generated model in-process without ever generating here."""
    return load_model(str(path), model_dir=model_dir or None, generate=False)


class Regenerator:
    """The node's ``~/regenerate_model`` service: one request at a time (a second gets BUSY), the
    generation in a limited child process, the result installed through ``install(base, robot)``
    (which raises RegenError when the node cannot take it, e.g. it was cleaned up meanwhile).

    ``params()`` returns the node's current validated parameters; ``not_ready()`` a reason why a
    model cannot be activated now ('' when it can), asked before generating. Definitions sent as text are
    written to a private temporary folder, created on the first such request and removed by
    ``close`` (the node's shutdown): no file outlives the node."""

    def __init__(self, params, install, not_ready, stats, logger):
        self._params, self._install, self._stats, self._logger = params, install, stats, logger
        self._not_ready = not_ready
        self._lock = threading.Lock()
        self._cancel = threading.Event()
        self._request_dir = None

    def cancel(self):
        """Kill a running generation (SIGTERM of the node: shutdown never waits for it)."""
        self._cancel.set()

    def close(self):
        self.cancel()
        with self._lock:             # a running request ends first (cancelled: at once)
            if self._request_dir is not None:
                shutil.rmtree(self._request_dir, ignore_errors=True)
                self._request_dir = None

    def _requests(self):
        if self._request_dir is None:
            self._request_dir = tempfile.mkdtemp(prefix='pkm_dynamics_requests_')
        return self._request_dir

    def handle(self, request, cls):
        """The RegenerateModel response to ``request`` (``cls``: RegenerateModel.Response)."""
        if not self._params()['allow_regeneration']:
            return cls(status=cls.DISABLED, message='regeneration is off (parameter '
                       'allow_regeneration is false); the current model stays active')
        if not self._lock.acquire(blocking=False):
            return cls(status=cls.BUSY, message='busy: another regeneration is running; the '
                       'current model stays active')
        try:
            if self._cancel.is_set():
                return cls(status=cls.FAILED, message='the node is stopping')
            return self._regenerate(request, cls)
        finally:
            self._lock.release()

    def _regenerate(self, request, cls):
        p = self._params()
        response = cls()
        what = 'definition_yaml' if request.definition_yaml else bounded(repr(request.robot), 80)
        self._stats.regeneration = f'running ({what})'
        try:
            refused = self._not_ready() if request.activate else ''
            if refused:
                raise RegenError(refused, 'REFUSED')
            path = prepare(request.robot, request.definition_yaml,
                           self._requests() if request.definition_yaml else '',
                           p['definition_dirs'])
            summary = generate(path, p['model_dir'], p['regeneration_timeout'],
                               p['regeneration_memory_mib'] * (1 << 20), self._cancel)
            response.model_path = str(summary.get('model_path', ''))[:400]
            response.definition_sha256 = str(summary.get('definition_sha256', ''))[:64]
            response.generation_seconds = float(summary.get('generation_seconds', 0.0))
            response.weighted_operations = int(summary.get('weighted_operations', 0))
            msg = f'generated {path.name} in {response.generation_seconds:.2f} s'
            if request.activate:
                base = load(path, p['model_dir'])
                self._install(base, request.robot if not request.definition_yaml else path)
                response.active = True
                msg += f'; activated {base.name} ({base.structure_sha256[:12]})'
            response.success, response.status = True, cls.OK
            response.message = bounded(msg)
            self._stats.inc('regenerations_ok')
            self._stats.regeneration = bounded(f'idle (last ok: {msg})')
            self._logger.info(f'regeneration: {response.message}')
        except Exception as exc:  # noqa: BLE001 - the old model stays
            status = getattr(exc, 'status', 'FAILED')
            text = str(exc) if isinstance(exc, RegenError) else f'{type(exc).__name__}: {exc}'
            keep = {k: getattr(response, k) for k in ('model_path', 'definition_sha256',
                                                      'generation_seconds', 'weighted_operations')}
            response = cls(status=getattr(cls, status, cls.FAILED), success=False,
                           message=bounded(f'{text}; the current model stays active'), **keep)
            self._stats.inc('regenerations_failed')
            self._stats.regeneration = bounded(f'idle (last failed: {text})')
            self._logger.warn(f'regeneration failed: {bounded(text, 300)}')
        return response
