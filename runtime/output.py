"""Experiment outputs: ``metrics.json`` (every number finite) and PNG plots, written atomically."""
from __future__ import annotations

import json
import math
import os
import tempfile

import numpy as np


def _plain(v, path="metrics"):
    if isinstance(v, dict):
        return {str(k): _plain(x, f"{path}.{k}") for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x, f"{path}[{i}]") for i, x in enumerate(v)]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist(), path)
    if isinstance(v, (np.floating, float)):
        if not math.isfinite(float(v)):
            raise ValueError(f"{path} is not finite ({v})")
        return float(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    return v


def write_metrics(folder: str, metrics: dict) -> str:
    """Write ``folder/metrics.json``; refuses (ValueError naming the key) any NaN/Inf."""
    data = _plain(metrics)
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, "metrics.json")
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".json")
    with os.fdopen(fd, "w") as fh:
        json.dump(data, fh, indent=2, sort_keys=True)
        fh.write("\n")
    os.replace(tmp, path)
    return path


def save_figure(fig, folder: str, name: str) -> str:
    """Save a matplotlib figure as ``folder/name.png`` (atomically) and close it."""
    import matplotlib.pyplot as plt

    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"{name}.png")
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".png")
    os.close(fd)
    fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    os.replace(tmp, path)
    return path
