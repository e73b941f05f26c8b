"""Checkpoint files without pickle: pytrees and array dicts as .npz, metadata as JSON, written atomically.

Every write goes to a temporary file in the same directory and is renamed into place, so a killed process
leaves either the old file or the new one, never half of one. `manifest.json` records the size and SHA-256
of every file of a checkpoint; it is written last and checked on load, so a truncated or foreign file is
reported instead of being half-read.

A checkpoint *directory* is replaced as a whole (`replace_directory`): the new one is written under
NAME.tmp, the old one renamed to NAME.old, the new one renamed to NAME, NAME.old removed. A process killed
at any step leaves the newest complete checkpoint under one of the three names; `newest_complete` finds it
and `settle` moves it back to NAME and removes the others.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import io
import json
import os
import platform
import shutil
import time
import zipfile
from pathlib import Path
from typing import Any, NamedTuple

import jax
import numpy as np


class CheckpointError(RuntimeError):
    """A checkpoint is missing, truncated, corrupt or from an incompatible configuration or version."""


class GhggWarning(UserWarning):
    """Something the user should know that does not stop the command."""


class VersionWarning(GhggWarning):
    """A checkpoint was written under other library versions: a resume may not be bit-for-bit exact."""


VERSIONED = ("jax", "jaxlib", "mujoco", "numpy")  # the libraries whose version can change a run's numbers
# XLA compiles for the host processor, so the same code and seed on another CPU model may round differently (seen
# from the first updates on between two machines whose libraries were the same).
CPU_FIELDS = ("vendor_id", "cpu family", "model", "model name")
CPU_SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512_bf16", "amx_tile")


def cpu_identity() -> str:
    """The processor as XLA sees it: vendor, family, model and the SIMD extensions it may use (Linux's
    /proc/cpuinfo), or `platform.processor()` where that file is missing."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.processor() or platform.machine()
    fields: dict[str, str] = {}
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key in CPU_FIELDS + ("flags",) and key not in fields:
            fields[key] = value.strip()
    flags = set(fields.pop("flags", "").split())
    described = ", ".join(fields[key] for key in CPU_FIELDS if fields.get(key))
    simd = " ".join(flag for flag in CPU_SIMD_FLAGS if flag in flags)
    return f"{described or platform.machine()} [{simd}]"


def library_versions() -> dict[str, str]:
    """Python's and the numerically relevant libraries' versions and the processor, recorded in every manifest."""
    versions = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    versions["cpu"] = cpu_identity()
    return versions


def version_differences(recorded: dict[str, str] | None) -> list[str]:
    """'name recorded -> now' for every version that differs from this process's (none when not recorded)."""
    if not recorded:
        return []
    now = library_versions()
    return [f"{name} {recorded[name]} -> {now.get(name)}" for name in sorted(recorded)
            if recorded[name] != now.get(name)]


def sync_directory(directory: Path) -> None:
    """Flush a directory's entries (renames into it) to disk, so that they survive a power loss too."""
    descriptor = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def atomic_write(path: Path, write) -> None:
    """Write a file through `write(binary handle)` into a temporary file, flushed, then renamed into place.

    An OSError (a full disk) names `path` (a failed write or flush names no file of its own), and the temporary
    file is removed, so that the space it took is free again.
    """
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise OSError(error.errno, error.strerror or str(error), str(path)) from error
    sync_directory(path.parent)


def write_json(path: Path, data: Any) -> None:
    atomic_write(Path(path), lambda handle: handle.write(json.dumps(data, indent=2, sort_keys=True).encode()))


def read_json(path: Path) -> Any:
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise CheckpointError(f"{path} is missing") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise CheckpointError(f"{path} is not valid JSON (truncated or corrupt?): {error}") from error


def write_arrays(path: Path, arrays: dict[str, np.ndarray]) -> None:
    atomic_write(Path(path), lambda handle: np.savez(handle, **arrays))


def read_arrays(path: Path, content: bytes | None = None) -> dict[str, np.ndarray]:
    """All arrays of an .npz file (or of its `content`, read before); object arrays are refused
    (allow_pickle=False)."""
    try:
        with np.load(path if content is None else io.BytesIO(content), allow_pickle=False) as data:
            return {key: data[key] for key in data.files}
    except FileNotFoundError:
        raise CheckpointError(f"{path} is missing") from None
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as error:
        raise CheckpointError(f"{path} cannot be read (truncated or corrupt?): {error}") from error


def pytree_to_arrays(tree: Any) -> dict[str, np.ndarray]:
    """Flatten a pytree into {key-path string: array}; the structure comes back from a template."""
    leaves, _ = jax.tree_util.tree_flatten_with_path(tree)
    return {jax.tree_util.keystr(path): np.asarray(leaf) for path, leaf in leaves}


def arrays_to_pytree(template: Any, arrays: dict[str, np.ndarray], what: str) -> Any:
    """Fill `template`'s structure with `arrays`, checking every key, shape and dtype."""
    leaves, treedef = jax.tree_util.tree_flatten_with_path(template)
    expected = {jax.tree_util.keystr(path) for path, _ in leaves}
    if set(arrays) != expected:
        missing, extra = sorted(expected - set(arrays)), sorted(set(arrays) - expected)
        raise CheckpointError(f"{what}: the checkpoint's arrays do not match this configuration "
                              f"(missing {missing[:5]}, unexpected {extra[:5]})")
    values = []
    for path, leaf in leaves:
        key = jax.tree_util.keystr(path)
        value = arrays[key]
        if value.shape != np.shape(leaf) or value.dtype != np.asarray(leaf).dtype:
            raise CheckpointError(f"{what}{key}: expected shape {np.shape(leaf)} {np.asarray(leaf).dtype}, "
                                  f"found {value.shape} {value.dtype}; the checkpoint is from another configuration")
        values.append(jax.numpy.asarray(value))
    return jax.tree_util.tree_unflatten(treedef, values)


def file_digest(path: Path) -> dict[str, Any]:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return {"size": Path(path).stat().st_size, "sha256": digest.hexdigest()}


def write_manifest(directory: Path, files: list[str], meta: dict[str, Any]) -> None:
    """Record size and hash of `files` (relative to `directory`) plus `meta`; the manifest is written last."""
    directory = Path(directory)
    write_json(directory / "manifest.json", {**meta, "files": {name: file_digest(directory / name) for name in files}})


def verify_manifest(directory: Path) -> dict[str, Any]:
    """The manifest's metadata, after checking that every listed file exists with its recorded size and hash."""
    directory = Path(directory)
    manifest = read_json(directory / "manifest.json")
    for name, expected in _manifest_files(directory, manifest).items():
        path = directory / name
        if not path.is_file():
            raise CheckpointError(f"checkpoint file {path} is missing")
        _check_digest(path, file_digest(path), expected)
    return manifest


def _check_digest(path: Path, found: dict[str, Any], expected: dict[str, Any]) -> None:
    if found != expected:
        raise CheckpointError(f"checkpoint file {path} is truncated or corrupt: expected {expected['size']} bytes "
                              f"with sha256 {expected['sha256'][:12]}…, found {found['size']} bytes with "
                              f"sha256 {found['sha256'][:12]}…")


def _manifest_files(directory: Path, manifest: Any) -> dict[str, dict[str, Any]]:
    """The manifest's {file name: size and sha256}, its shape checked."""
    files = manifest.get("files") if isinstance(manifest, dict) else None
    well_formed = isinstance(files, dict) and is_integer(manifest.get("iteration", 0)) and all(
        isinstance(name, str) and "/" not in name and isinstance(entry, dict) and is_integer(entry.get("size"))
        and isinstance(entry.get("sha256"), str) for name, entry in files.items())
    if not well_formed:
        raise CheckpointError(f"{directory / 'manifest.json'}: expected an object whose files maps each file name "
                              f"to its size and sha256, and an integer iteration (as ghgg writes it), found "
                              f"{_shape(manifest)}; the checkpoint cannot be trusted")
    return files


def is_integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _shape(data: Any) -> str:
    """What a JSON value is, for a message about a file of the wrong shape."""
    if isinstance(data, dict):
        return f"an object with keys {sorted(map(str, data))[:8]}"
    return f"a JSON {type(data).__name__}"


# ------------------------------------------------------------------------------------- checkpoint directories

def _siblings(final: Path) -> tuple[Path, Path, Path]:
    final = Path(final)
    return final, final.with_name(final.name + ".tmp"), final.with_name(final.name + ".old")


def staging_directory(final: Path) -> Path:
    """An empty NAME.tmp beside `final` to write a new checkpoint into (a leftover one is removed)."""
    _, staging, _ = _siblings(final)
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    return staging


def replace_directory(final: Path) -> None:
    """Make the complete NAME.tmp the checkpoint NAME; at every step one complete checkpoint is on disk.

    Called only when NAME is complete or absent (as it is after `settle`), so NAME.old holds nothing needed.
    """
    final, staging, old = _siblings(final)
    shutil.rmtree(old, ignore_errors=True)  # left by an earlier save whose clean-up failed
    if final.exists():
        final.rename(old)
    staging.rename(final)
    sync_directory(final.parent)
    shutil.rmtree(old, ignore_errors=True)


def complete_manifest(directory: Path) -> dict[str, Any] | None:
    """The manifest of a checkpoint directory whose files all match it, else None."""
    if not (directory / "manifest.json").is_file():
        return None
    try:
        return verify_manifest(directory)
    except CheckpointError:
        return None


def newest_complete(final: Path) -> tuple[Path, dict[str, Any]] | None:
    """The newest complete checkpoint among NAME, NAME.tmp and NAME.old, with its manifest; None if there is none.

    Raises:
        CheckpointError: NAME exists but is incomplete while NAME.tmp is not complete. A save never leaves
            that (NAME is only replaced by renames, and only removed when a complete NAME.tmp exists), so
            NAME was damaged afterwards; the error names the file and its checksum.
    """
    final, staging, old = _siblings(final)
    found = [(d, m) for d in (final, staging, old) if d.is_dir() and (m := complete_manifest(d)) is not None]
    if final.exists() and not any(d in (final, staging) for d, _ in found):
        verify_manifest(final)  # raises with the name and checksum of the damaged file
        raise CheckpointError(f"{final} is not a complete checkpoint")
    if not found:
        return None
    return max(found, key=lambda item: item[1].get("iteration", -1))  # max keeps the first of equals: NAME


class Snapshot(NamedTuple):
    """A complete checkpoint as it was read: its directory, manifest and the files' bytes, checked against it."""

    directory: Path
    manifest: dict[str, Any]
    files: dict[str, bytes]


# A reader that finds no complete checkpoint while a save renames or removes directories looks again; a save takes
# well under a second, so this many looks 50 ms apart outlast one.
READ_ATTEMPTS = 100
READ_PAUSE_S = 0.05


def read_newest_complete(final: Path) -> Snapshot | None:
    """The newest complete checkpoint among NAME, NAME.tmp and NAME.old, read while a training process may be saving
    a new one: the old or the new one, never an error.

    Each file is read once and its bytes checked against the manifest read with them, so a directory renamed between
    two reads is noticed, not half-read. When none was complete while the three directories changed (a save going
    on), it looks again, up to READ_ATTEMPTS times; otherwise the answer is `newest_complete`'s (None, or its error
    naming the damaged file).
    """
    final, staging, old = _siblings(final)
    for _ in range(READ_ATTEMPTS):
        before = _directory_states((final, staging, old))
        found = [snapshot for directory in (final, staging, old) if (snapshot := _read_snapshot(directory))]
        if found:
            return max(found, key=lambda snapshot: snapshot.manifest.get("iteration", -1))
        if _directory_states((final, staging, old)) == before:
            break
        time.sleep(READ_PAUSE_S)
    newest = newest_complete(final)
    return None if newest is None else _read_snapshot(newest[0])


def _directory_states(directories: tuple[Path, ...]) -> tuple[tuple[int, int] | None, ...]:
    """Identity and last change of each directory (None where absent): a save changes one of them at every step."""
    states = []
    for directory in directories:
        try:
            stat = os.stat(directory)
        except OSError:
            states.append(None)
            continue
        states.append((stat.st_ino, stat.st_mtime_ns))
    return tuple(states)


def _read_snapshot(directory: Path) -> Snapshot | None:
    """The checkpoint in `directory` read whole and checked, or None where it is not (or no longer) complete."""
    try:
        manifest = json.loads((directory / "manifest.json").read_bytes())
        files = {}
        for name, expected in _manifest_files(directory, manifest).items():
            content = (directory / name).read_bytes()
            _check_digest(directory / name, {"size": len(content), "sha256": hashlib.sha256(content).hexdigest()},
                          expected)
            files[name] = content
    except (OSError, ValueError, CheckpointError):
        return None
    return Snapshot(Path(directory), manifest, files)


def settle(final: Path, chosen: Path | None) -> None:
    """Leave only `chosen` (one of NAME, NAME.tmp, NAME.old; None: none of them), under the name NAME.

    Every step keeps `chosen` intact, so a kill here is recovered by the next `newest_complete` + `settle`.
    """
    final, staging, old = _siblings(final)
    for directory in (staging, old):
        if directory != chosen:
            shutil.rmtree(directory, ignore_errors=True)
    if chosen != final:
        shutil.rmtree(final, ignore_errors=True)
        if chosen is not None:
            chosen.rename(final)
