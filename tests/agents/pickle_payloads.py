"""Hostile files for the safe-loading tests: a pickle that runs code, and an SB3 zip carrying it."""

from __future__ import annotations

import base64
import json
import zipfile
from pathlib import Path


class Touch:
    """Unpickling this runs ``open(path, 'w')``: a stand-in for any code."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def poison_model(src: Path, dest: Path, key: str, marker: Path) -> None:
    """Copy an SB3 zip, putting a pickled payload into the data entry ``key``."""
    import cloudpickle

    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w") as zout:
        for item in zin.infolist():
            raw = zin.read(item.filename)
            if item.filename == "data":
                data = json.loads(raw)
                payload = base64.b64encode(cloudpickle.dumps(Touch(marker))).decode()
                data[key] = {":type:": "<class 'object'>", ":serialized:": payload}
                raw = json.dumps(data).encode()
            zout.writestr(item, raw)
