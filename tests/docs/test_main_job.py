"""The main job's PASS/FAIL: a number within its tolerance passes, one outside it or missing fails."""

from __future__ import annotations

import json

from agents.main_job import EXPECTED, FIGURES, main


def _write(out, shift: float = 0.0, drop: str | None = None) -> None:
    for c in EXPECTED:
        p = out / c.file
        p.parent.mkdir(parents=True, exist_ok=True)
        data = json.loads(p.read_text()) if p.exists() else {}
        node = data
        for k in c.path[:-1]:
            node = node.setdefault(k, {})
        node[c.path[-1]] = c.expected + (shift if c.tolerance > 0 else 0.0)
        p.write_text(json.dumps(data))
    (out / "figures").mkdir(exist_ok=True)
    for f in FIGURES:
        if f != drop:
            (out / "figures" / f).write_bytes(b"png")


def test_expected_numbers_pass_and_a_drift_fails(tmp_path, capsys):
    _write(tmp_path)
    assert main(["--out", str(tmp_path)]) == 0
    assert "PASS: 8 of 8 checks" in capsys.readouterr().out
    _write(tmp_path, shift=2e-3)  # past every tolerance (largest 1e-3)
    assert main(["--out", str(tmp_path)]) == 1
    text = capsys.readouterr().out
    assert "FAIL  shipped PPO, nominal MDEP-v0, Delta v/c" in text and text.rstrip().endswith("checks")


def test_a_missing_figure_fails(tmp_path, capsys):
    _write(tmp_path, drop="fig2_spectra.png")
    assert main(["--out", str(tmp_path)]) == 1
    assert "missing: fig2_spectra.png" in capsys.readouterr().out
