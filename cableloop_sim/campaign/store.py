"""Finished tasks under ``--out``: one file per task, written whole (a temporary file renamed
into place), keyed by the task, so a campaign resumed after a stop or a crash recomputes only
what is missing, and a task that ran twice (a worker lost after finishing it) is stored once."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .spec import SpecError

MANIFEST = "campaign.json"


class TaskStore:
    def __init__(self, out: str | os.PathLike[str]):
        self.root = Path(out)
        self.dir = self.root / "tasks"

    def open(self, fingerprint: str, spec_text: str, header: dict[str, Any]) -> None:
        """Create the directory, or check that it holds this campaign (same spec fingerprint)."""
        manifest = self.root / MANIFEST
        if manifest.is_file():
            try:
                old = json.loads(manifest.read_text())
            except (OSError, ValueError) as exc:
                raise SpecError(f"{manifest}: not a campaign manifest ({exc}); use another --out") from None
            if old.get("fingerprint") != fingerprint:
                raise SpecError(f"{self.root} holds another campaign (spec fingerprint {old.get('fingerprint')}, this "
                                f"one {fingerprint}): use another --out, or delete it to start again")
        elif self.root.exists() and any(self.root.iterdir()):
            raise SpecError(f"{self.root} exists and is not a campaign directory: use another --out")
        self.dir.mkdir(parents=True, exist_ok=True)
        _write_text(self.root / "spec.yaml", spec_text)
        _write_text(manifest, json.dumps({"fingerprint": fingerprint, **header}, indent=2, default=str))

    def finished(self) -> set[str]:
        if not self.dir.is_dir():
            return set()
        # a temporary file (".KEY.PID.tmp.*", left by a crash mid-write) is not a finished task
        return {p.name.split(".")[0] for p in self.dir.iterdir()
                if p.suffix in (".npz", ".json") and not p.name.startswith(".")}

    def put(self, key: str, result: Any) -> None:
        if isinstance(result, dict) and all(isinstance(v, np.ndarray) for v in result.values()):
            path = self.dir / f"{key}.npz"
            tmp = path.with_name(f".{key}.{os.getpid()}.tmp.npz")
            np.savez(tmp, **result)
        else:
            path = self.dir / f"{key}.json"
            tmp = path.with_name(f".{key}.{os.getpid()}.tmp.json")
            tmp.write_text(json.dumps(result, default=_plain))
        os.replace(tmp, path)

    def get(self, key: str) -> Any:
        npz = self.dir / f"{key}.npz"
        if npz.is_file():
            with np.load(npz) as f:
                return {k: f[k] for k in f.files}
        return json.loads((self.dir / f"{key}.json").read_text())

    def update_manifest(self, **fields: Any) -> None:
        manifest = self.root / MANIFEST
        data = json.loads(manifest.read_text())
        data.update(fields)
        _write_text(manifest, json.dumps(data, indent=2, default=str))


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
