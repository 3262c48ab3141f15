"""Where rmc writes and how: the cache directory for build products, and writes that never leave half a file.

Build products (cffi libraries, firmware objects and images, generated sources for them) go to the cache
directory: $RMC_CACHE_DIR, else $XDG_CACHE_HOME/rmc, else ~/.cache/rmc. Never into the installed package or a
source tree. This module is the bottom layer: it imports nothing else of rmc.
"""
import contextlib
import os
import pathlib
import tempfile

CACHE_ENV = "RMC_CACHE_DIR"


def cache_dir(*parts):
    """The cache directory (or a subdirectory of it), created on first use."""
    base = os.environ.get(CACHE_ENV)
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = os.path.join(xdg, "rmc")
    path = pathlib.Path(base).joinpath(*parts)
    path.mkdir(parents=True, exist_ok=True)
    return path


@contextlib.contextmanager
def replacing(path):
    """Yield a temporary path beside `path`; when the block succeeds it replaces `path` in one rename, when it
    fails it is removed. The file gets the mode a plain open() would give it (umask applied)."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp = pathlib.Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_atomic(path, content):
    """Write text or bytes to path through `replacing`."""
    with replacing(path) as tmp:
        if isinstance(content, bytes):
            tmp.write_bytes(content)
        else:
            tmp.write_text(content)
    return pathlib.Path(path)


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_writable_dir(path, what):
    """Raise OSError, with a message naming `what`, unless a file can be created in directory `path` (tried by
    creating and removing one: permission bits do not tell for root or read-only file systems)."""
    path = pathlib.Path(path)
    if not path.is_dir():
        raise OSError(f"{what}: directory {str(path)!r} does not exist")
    try:
        fd, probe = tempfile.mkstemp(prefix=".rmc-probe.", dir=path)
    except OSError as e:
        raise OSError(f"{what}: cannot write in {str(path)!r}: {e.strerror}") from None
    os.close(fd)
    os.unlink(probe)


def bundled_names(directory):
    """The names of the TOML descriptions shipped in directory (robot presets, plant profiles), sorted."""
    return tuple(sorted(p.stem for p in pathlib.Path(directory).glob("*.toml")))


def bundled_text(directory, name, what, error):
    """The text of the shipped description `name` in directory, or error(message) naming the ones there are;
    what words it ("robot preset": "no robot preset 'x' (presets: ...)")."""
    path = pathlib.Path(directory) / f"{name}.toml"
    if not path.is_file():
        raise error(f"no {what} {name!r} ({what.split()[-1]}s: {', '.join(bundled_names(directory))})")
    return path.read_text()


def text_unless_named(spec, names, what, named, error):
    """A command line's NAME|FILE (--robot, --plant): None where spec is one of names, else the text of the file
    it names. error(message) where it is neither, or where the file cannot be read; what and named word the
    messages ("robot", "preset")."""
    if spec in names:
        return None
    path = pathlib.Path(spec)
    if not path.is_file():
        raise error(f"{what} {spec!r} is neither a {named} ({', '.join(names)}) nor an existing file")
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise error(f"cannot read {what} file {spec}: {getattr(e, 'strerror', None) or e}") from None
