"""The one way an export writes its files: into ``--out`` and nowhere else.

``--out`` itself is what the user named (created if missing; it may be a link to a folder). Inside
it nothing is followed: a file or subfolder of the export that exists as a symbolic link is
refused (ExportError), subfolders are opened without following links (``O_NOFOLLOW`` relative to
the folder's descriptor, so a link planted between the check and the write is refused too), and a
file is written as a temporary file in its folder that is then renamed over the old name, so an
existing entry (a hard link to a file elsewhere, too) is replaced, never written through. An
empty ``--out`` is refused: it would mean the current folder.
"""

import os
from pathlib import PurePosixPath
import stat

from pkm_dynamics.core.errors import excerpt
from pkm_dynamics.export.errors import ExportError

_DIR_FLAGS = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_NOFOLLOW", 0)


def write_files(out_dir, files):
    """Write ``files`` ({relative POSIX path: text}) into the folder ``out_dir``; returns nothing."""
    root = checked_out_dir(out_dir)
    for rel, text in files.items():
        _write_one(root, out_dir, rel, text)


def checked_out_dir(out_dir):
    """``out_dir`` as a str, created if missing; ExportError if it is empty or not a folder."""
    text = os.fspath(out_dir)
    if not text.strip():
        raise ExportError("--out is empty: name the output folder (it is created if missing)")
    if os.path.lexists(text) and not os.path.isdir(text):
        raise ExportError(f"--out {excerpt(text, 120)}: exists and is not a folder")
    os.makedirs(text, exist_ok=True)
    return text


def _write_one(root, out_dir, rel, text):
    parts = PurePosixPath(rel).parts
    if not parts or PurePosixPath(rel).is_absolute() or any(p in ("", ".", "..") for p in parts):
        raise ExportError(f"export file name {excerpt(rel, 80)} is not a plain relative path")
    fd = os.open(root, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        for k, part in enumerate(parts[:-1]):
            try:
                os.mkdir(part, dir_fd=fd)
            except FileExistsError:
                pass
            child = _enter(fd, part, out_dir, parts[:k + 1])
            os.close(fd)
            fd = child
        _replace(fd, parts[-1], text, out_dir, rel)
    finally:
        os.close(fd)


def _enter(fd, part, out_dir, sub):
    """A new descriptor of the subfolder ``part`` of ``fd``; a link is refused."""
    try:
        return os.open(part, _DIR_FLAGS, dir_fd=fd)
    except OSError:
        if _is_link(fd, part):
            raise _link_error(out_dir, "/".join(sub)) from None
        raise


def _replace(fd, name, text, out_dir, rel):
    """Write ``name`` in the folder ``fd``: a temporary file renamed over it (never through it)."""
    if _is_link(fd, name):
        raise _link_error(out_dir, rel)
    tmp = f".{name}.{os.getpid()}.tmp"
    wfd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666, dir_fd=fd)
    try:
        with os.fdopen(wfd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, name, src_dir_fd=fd, dst_dir_fd=fd)
    except BaseException:
        try:
            os.unlink(tmp, dir_fd=fd)
        except OSError:
            pass
        raise


def _is_link(fd, name):
    try:
        return stat.S_ISLNK(os.lstat(name, dir_fd=fd).st_mode)
    except FileNotFoundError:
        return False


def _link_error(out_dir, rel):
    return ExportError(f"--out {excerpt(os.fspath(out_dir), 120)}: {excerpt(rel, 80)} is a symbolic link; an export "
                       "never writes through a link (remove it, or choose an empty folder)")
