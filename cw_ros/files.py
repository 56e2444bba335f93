"""Reading the files a user hands the project, safely: size limits, alias-free YAML, short reprs.

A bottom-layer module (it imports nothing of cw_ros), used by the site files (``warning``), the
vehicle catalogue (``vehicles``) and the bag metadata (``bags``).

- :func:`read_text` refuses a file larger than a limit before reading it (a site file is a few
  kB; a 2 GB "site file" is a mistake or an attack, not configuration).
- :func:`load_yaml` parses with ``yaml.SafeLoader`` semantics (no Python objects), refuses a key
  given twice (the second would silently win) and refuses aliases: a 6.5 kB file of nested
  aliases (a "billion laughs" bomb) expands to gigabytes when its values are built or printed.
  Anchors without aliases are harmless and accepted.
- :func:`short` is the repr that error messages embed: at most ``limit`` characters, so a huge
  value never becomes a huge message.
- :func:`write_atomic` writes a file so that a reader sees the old content or the new, never a
  part (the project's rule for every file it writes: surfaces, progress files, site models).
"""

import os
import pathlib
import tempfile

import yaml

#: Default size limit of a configuration file (site, vehicle, parameter, bag metadata), bytes.
MAX_CONFIG_BYTES = 1 << 20


class FileLimitError(ValueError):
    """A file is larger than the limit for its kind, or its YAML uses a refused feature."""


def read_text(path, max_bytes=MAX_CONFIG_BYTES, what="file"):
    """The text of ``path`` (UTF-8) if it is at most ``max_bytes`` long.

    Raises
    ------
    FileLimitError
        The file is larger than ``max_bytes`` (the message names the file, its size and the
        limit).
    OSError
        The file cannot be read.
    """
    path = pathlib.Path(path)
    size = path.stat().st_size
    if size > max_bytes:
        raise FileLimitError(f"{path}: {what} of {size} bytes is larger than the limit of "
                             f"{max_bytes} bytes")
    with open(path, "rb") as fh:
        data = fh.read(max_bytes + 1)   # the file may have grown since stat()
    if len(data) > max_bytes:
        raise FileLimitError(f"{path}: {what} is larger than the limit of {max_bytes} bytes")
    return data.decode("utf-8")


class _StrictLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` without aliases and without repeated keys."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None, None, f"alias *{str(event.anchor)[:40]} refused: aliases are not "
                "allowed in this file (write the value out)", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                repeated = key in seen
            except TypeError:       # an unhashable key: SafeLoader reports it below
                break
            if repeated:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {short(key)}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


def load_yaml(text):
    """Parse YAML ``text`` with :class:`_StrictLoader` (see the module docstring).

    Raises ``yaml.YAMLError`` (with the line and column) for invalid YAML, an alias or a
    repeated key.
    """
    return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader subclass)


def short(value, limit=80):
    """``repr(value)`` cut to at most ``limit`` characters (``...`` and the full length)."""
    try:
        text = repr(value)
    except Exception:  # a repr that fails must not hide the error being reported
        text = f"<{type(value).__name__}>"
    if len(text) <= limit:
        return text
    return f"{text[:limit - 20]}... ({len(text)} chars)"


def write_atomic(path, write, binary=True):
    """Write ``path`` atomically: ``write(fh)`` fills a temporary file in the same folder.

    The temporary file is flushed, fsynced and renamed over ``path`` (``os.replace``, atomic on
    POSIX).

    On any exception the temporary file is removed and ``path`` is untouched.  The file gets
    the usual mode (0666 less the umask; ``mkstemp`` alone would give 0600).
    """
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb" if binary else "w", **({} if binary else
                                                        {"encoding": "utf-8"})) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
