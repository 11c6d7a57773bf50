"""batch_files: a batch's output folder: the manifest that names the batch, resume or refusal
of a folder holding another batch, and summary.csv appended line by line (a torn line dropped)."""

from __future__ import annotations

import json

import pytest

from casadi_interp.batch.files import SUMMARY, Summary, manifest, prepare_out, save_figure
from casadi_interp.errors import InputError


def test_prepare_out_resumes_the_same_batch_and_refuses_another(tmp_path):
    out = tmp_path / "o"
    want = manifest("ab" * 32, 3, {"robot": "irb120", "duration": 2.0})
    assert want["targets_sha256"] == "ab" * 32 and want["n_targets"] == 3
    assert prepare_out(out, want, force=False) is False  # a fresh folder
    assert json.loads((out / "batch.json").read_text()) == want
    Summary(out / "summary.csv").close()
    assert prepare_out(out, want, force=False) is True  # the same batch: resume
    other = manifest("cd" * 32, 3, {"robot": "irb120", "duration": 2.0})
    with pytest.raises(InputError, match="holds another batch .*--force"):
        prepare_out(out, other, force=False)
    assert prepare_out(out, other, force=True) is False
    assert not (out / "summary.csv").exists()  # cleared for the new batch
    assert json.loads((out / "batch.json").read_text()) == other


def test_summary_appends_rows_and_drops_a_torn_last_line(tmp_path):
    path = tmp_path / "summary.csv"
    s = Summary(path)
    s.append({"index": 1, "status": "solved", "success": 1})
    s.append({"index": 0, "status": "worker_lost", "success": 0})
    s.close(sort=False)
    with open(path, "a") as f:
        f.write("2,half a li")  # killed mid-write
    again = Summary(path)
    assert again.done() == {1}  # a target lost with its worker is planned again
    assert sorted(again.rows) == [0, 1]
    again.append({"index": 0, "status": "solved", "success": 1})
    again.close()  # sorted: one row per index, in index order
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(SUMMARY) and len(lines) == 3
    assert [ln.split(",")[0] for ln in lines[1:]] == ["0", "1"]
    final = Summary(path)
    assert final.done() == {0, 1}
    final.close(sort=False)
    path.write_text("index,colour\n")
    with pytest.raises(InputError, match="not a summary.csv of this version"):
        Summary(path)


def test_save_figure_writes_a_png_atomically(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(2, 2))
    path = tmp_path / "feasibility.png"
    save_figure(fig, path, dpi=50)
    first = path.read_bytes()
    assert first.startswith(b"\x89PNG\r\n\x1a\n")
    assert [p.name for p in tmp_path.iterdir()] == ["feasibility.png"]  # no temporary left

    def broken(*a, **k):  # a render that dies half-way must leave the earlier file whole
        a[0].write(b"\x89PNG half")
        raise RuntimeError("render failed")

    fig.savefig = broken
    with pytest.raises(RuntimeError, match="render failed"):
        save_figure(fig, path, dpi=50)
    assert path.read_bytes() == first
    assert [p.name for p in tmp_path.iterdir()] == ["feasibility.png"]
    plt.close(fig)
