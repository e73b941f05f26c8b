"""Checkpoint files without pickle: pytrees and array dicts as .npz, metadata as JSON, written atomically.

Every write goes to a temporary file in the same directory and is renamed into place, so a killed process
leaves either the old file or the new one, never half of one. `manifest.json` records the size and SHA-256
of every file of a checkpoint; it is written last and checked on load, so a truncated or foreign file is
reported instead of being half-read.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from pathlib import Path
from typing import Any

import jax
import numpy as np


class CheckpointError(RuntimeError):
    """A checkpoint is missing, truncated, corrupt or from an incompatible configuration or version."""


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as handle:
        write(handle)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def write_json(path: Path, data: Any) -> None:
    _atomic_write(Path(path), lambda handle: handle.write(json.dumps(data, indent=2, sort_keys=True).encode()))


def read_json(path: Path) -> Any:
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise CheckpointError(f"{path} is missing") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise CheckpointError(f"{path} is not valid JSON (truncated or corrupt?): {error}") from error


def write_arrays(path: Path, arrays: dict[str, np.ndarray]) -> None:
    _atomic_write(Path(path), lambda handle: np.savez(handle, **arrays))


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    """All arrays of an .npz file; object arrays are refused (allow_pickle=False)."""
    try:
        with np.load(path, allow_pickle=False) as data:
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
    for name, expected in manifest.get("files", {}).items():
        path = directory / name
        if not path.is_file():
            raise CheckpointError(f"checkpoint file {path} is missing")
        found = file_digest(path)
        if found != expected:
            raise CheckpointError(f"checkpoint file {path} is truncated or corrupt: expected {expected['size']} bytes "
                                  f"with sha256 {expected['sha256'][:12]}…, found {found['size']} bytes with "
                                  f"sha256 {found['sha256'][:12]}…")
    return manifest
