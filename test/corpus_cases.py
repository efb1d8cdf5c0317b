"""Reading and materialising the cases of test/corpus/ (format: test/corpus/README.md).

Used by test_corpus.py (definitions, CLI, bags) and by the fuzz tests; other areas' runners may
use :func:`cases` and :func:`content` for their own kinds.
"""

import json
import re
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent
CORPUS = Path(__file__).resolve().parent / "corpus"
MARKER = "SECRETtoken"          # planted in cases; never allowed in an error message


def cases(*folders):
    """[(case id, case dict)] of the YAML/JSON case files under the given corpus subfolders."""
    out = []
    for folder in folders:
        for path in sorted((CORPUS / folder).rglob("*")):
            if path.suffix in (".yaml", ".json") and path.is_file():
                text = path.read_text(encoding="utf-8")
                case = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
                out.append((str(path.relative_to(CORPUS).with_suffix("")), case))
    return out


def content(spec):
    """A case input (text, {robot, replace, append, prepend}, {generate}, {hex}) -> str or bytes."""
    if isinstance(spec, str):
        return spec
    if "hex" in spec:
        return bytes.fromhex(spec["hex"])
    if "generate" in spec:
        g = spec["generate"]
        return g.get("prefix", "") + g["repeat"] * g["times"] + g.get("suffix", "")
    text = (REPO / "config" / "robots" / f"{spec['robot']}.yaml").read_text()
    for old, new in spec.get("replace", ()):
        assert old in text, f"case replaces text that is not in {spec['robot']}.yaml: {old[:60]!r}"
        text = text.replace(old, new, 1)
    return spec.get("prepend", "") + text + spec.get("append", "")


def as_bytes(data):
    return data if isinstance(data, bytes) else data.encode("utf-8", "surrogatepass")


def distinctive_tokens(data, allowed_text=""):
    """Runs of >= 10 letters/digits of ``data`` that a message must not contain (file text), minus
    those of ``allowed_text`` (a shipped definition, the command line)."""
    text = as_bytes(data).decode("utf-8", "replace")
    allowed = set(re.findall(r"[A-Za-z0-9_+/=]{10,}", allowed_text))
    return {t for t in re.findall(r"[A-Za-z0-9_+/=]{10,}", text) if not any(t in a for a in allowed)}


def base_texts():
    """Text a message may quote: the shipped definitions and the format's vocabulary (key names)."""
    files = sorted((REPO / "config" / "robots").glob("*.yaml")) + [REPO / "docs" / "robot-definition.md"]
    return "\n".join(p.read_text() for p in files)


def error_class(name):
    """The project's exception class of that name (pkm_dynamics.core.errors or a subpackage's errors)."""
    from pkm_dynamics.core import errors
    from pkm_dynamics.bags import errors as bag_errors

    for module in (errors, bag_errors):
        if hasattr(module, name):
            return getattr(module, name)
    raise AssertionError(f"unknown error class {name!r} in a corpus case")


def make_bag(recipe, path):
    """Write the bag of a recipe ({bytes}, {bytes_after_magic}, {from, keep|drop_last|flip_at|info|topics})."""
    import os

    path = Path(path)
    if "bytes" in recipe:
        path.write_bytes(as_bytes(recipe["bytes"]))
        return path
    if "bytes_after_magic" in recipe:
        path.write_bytes(b"\x89MCAP0\r\n" + bytes((i * 7919 + 13) % 251 for i in range(recipe["bytes_after_magic"])))
        return path
    source = REPO / "bags" / f"{recipe['from']}.mcap"
    data = source.read_bytes()
    if "keep" in recipe:
        data = data[: int(len(data) * recipe["keep"])]
    if "drop_last" in recipe:
        data = data[: -recipe["drop_last"]]
    if "flip_at" in recipe:
        k = int(len(data) * recipe["flip_at"])
        data = data[:k] + bytes([data[k] ^ 0x55]) + data[k + 1:]
    if "info" in recipe or "topics" in recipe:
        _rewrite(source, path, recipe.get("info", {}), recipe.get("topics"))
        return path
    path.write_bytes(data)
    os.utime(path)
    return path


def _rewrite(source, path, info_change, topics):
    """A copy of ``source`` with its pkm_dynamics metadata changed (None removes a key; 'drop' the record)."""
    from mcap.reader import make_reader

    from pkm_dynamics.bags.reader import INFO_RECORD
    from pkm_dynamics.bags.writer import BagWriter

    with open(source, "rb") as f:
        info = next(dict(m.metadata) for m in make_reader(f).iter_metadata() if m.name == INFO_RECORD)
    w = BagWriter(path)
    if info_change != "drop":
        for k, v in info_change.items():
            if v is None:
                info.pop(k, None)
            else:
                info[k] = v
        w.add_metadata("pkm_dynamics", info)
    with open(source, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(topics=topics):
            w.add_topic(channel.topic, schema.name)
            w.write(channel.topic, message.data, message.log_time)
    w.close()
