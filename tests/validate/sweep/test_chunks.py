"""The sweep's chunk store: each chunk carries its job's key and a checksum; a damaged, incomplete,
foreign or altered chunk is recomputed on --resume with the reason said; `.chunks` as a file is an error."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from validate.__main__ import main as cli
from validate.sweep import cli as sweep
from validate.sweep.store import ChunkRejected, Job, load_chunk, save_chunk

TINY = ["--grid", "plan.phi10_deg=40,41", "--grid", "plan.dphi10=-0.4:0.2:0.3", "--quiet", "--chunk", "4", "--workers", "0"]


def _job(key: str = "k1", phi=(40.0, 41.0)) -> Job:
    return Job(key, "b", 0, 0, {}, np.array(phi), np.zeros(len(phi)))


def _result(job: Job) -> dict[str, np.ndarray]:
    return {"phi10_deg": job.phi10_deg, "dphi10": job.dphi10, "consistent/plan/all_pass": np.array([True, False])}


def test_a_saved_chunk_loads_back(tmp_path: Path) -> None:
    job = _job()
    save_chunk(tmp_path / "c.npz", _result(job), job)
    got = load_chunk(tmp_path / "c.npz", job)
    assert np.array_equal(got["consistent/plan/all_pass"], [True, False])


@pytest.mark.parametrize("damage, reason", [
    ("truncate", "unreadable"),
    ("drop_key", "incomplete"),
    ("edit", "altered"),
])
def test_damaged_chunks_are_rejected_with_the_reason(tmp_path: Path, damage: str, reason: str) -> None:
    job = _job()
    path = tmp_path / "c.npz"
    save_chunk(path, _result(job), job)
    if damage == "truncate":
        path.write_bytes(b"")
    else:
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        if damage == "drop_key":
            arrays.pop("consistent|plan|all_pass")
        else:
            arrays["consistent|plan|all_pass"] = np.array([True, True])  # an edited verdict
        np.savez(path, **arrays)
    with pytest.raises(ChunkRejected, match=reason):
        load_chunk(path, job)


def test_a_chunk_of_another_job_is_foreign(tmp_path: Path) -> None:
    other = _job("k2")
    save_chunk(tmp_path / "c.npz", _result(other), other)
    with pytest.raises(ChunkRejected, match="foreign"):
        load_chunk(tmp_path / "c.npz", _job("k1"))


def test_resume_recomputes_bad_chunks_and_says_why(tmp_path: Path, monkeypatch, capsys) -> None:
    out = tmp_path / "out"
    assert cli(["sweep", *TINY, "--out", str(out)]) == 0
    rows = (out / "sweep.csv").read_text()
    c0, c1 = sorted((out / ".chunks").glob("*.npz"))
    shutil.copy(c0, c1)  # one chunk copied over the other's name: a foreign chunk
    calls = []
    real = sweep.run_chunk
    monkeypatch.setattr(sweep, "run_chunk", lambda job: calls.append(job.index) or real(job))
    capsys.readouterr()
    assert cli(["sweep", *TINY, "--out", str(out), "--resume"]) == 0
    assert calls == [1]
    assert f"recomputing chunk {c1.name}: foreign" in capsys.readouterr().err
    assert (out / "sweep.csv").read_text() == rows
    c0.write_bytes(c0.read_bytes()[:100])  # truncated
    assert cli(["sweep", *TINY, "--out", str(out), "--resume"]) == 0
    assert calls == [1, 0] and "unreadable" in capsys.readouterr().err
    assert (out / "sweep.csv").read_text() == rows


def test_chunks_as_a_file_is_a_clear_error(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / ".chunks").write_text("not a folder")
    assert cli(["sweep", *TINY, "--out", str(out)]) == 2
    assert "'.chunks' exists and is not a folder" in capsys.readouterr().err.replace(str(out) + "/", "'")


def test_a_full_disk_while_saving_a_chunk_names_it(tmp_path: Path, monkeypatch) -> None:
    import errno

    from leglab.errors import OutputError

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez", full)
    job = _job()
    with pytest.raises(OutputError, match=r"cannot write chunk '.*c\.npz': the disk is full"):
        save_chunk(tmp_path / "c.npz", _result(job), job)
    assert list(tmp_path.iterdir()) == []  # no temporary left
