"""Every tmp-then-rename writer uses a unique temporary file: writers of one path in parallel
threads never crash, the file is always one whole version, and readers skip the temporaries."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from grasp_type_bench._atomic import atomic_file, is_temp_file, write_text_atomic
from grasp_type_bench.learning.collection_store import _next_shard
from grasp_type_bench.learning.dataset import GraspDataset, load_dataset
from grasp_type_bench.learning.planner import default_model_path
from grasp_type_bench.learning.serialization import load_models, save_models
from grasp_type_bench.objects.download import _manifest, _save_manifest


def _parallel(n: int, work: Callable[[int], None]) -> None:
    barrier = threading.Barrier(n)
    errors: list[BaseException] = []

    def run(i: int) -> None:
        barrier.wait()
        try:
            work(i)
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, [repr(e) for e in errors]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _no_temporaries(folder: Path) -> None:
    assert not [p.name for p in folder.rglob("*") if is_temp_file(p)]


def test_text_writers_of_one_file(tmp_path: Path) -> None:
    path = tmp_path / "out" / "file.txt"
    texts = [str(i) * (1000 + i) for i in range(6)]
    _parallel(6, lambda i: [write_text_atomic(path, texts[i]) for _ in range(20)])
    assert path.read_text() in texts  # one whole version, never a mix
    assert [p.name for p in path.parent.iterdir()] == ["file.txt"]
    assert path.stat().st_mode & 0o777 == 0o666 & ~_umask()  # as open() would have made it


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "f.bin"
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_file(path) as fh:
        fh.write(b"half")
        raise RuntimeError("interrupted")
    assert path.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["f.bin"]


def test_model_files_saved_in_parallel(tmp_path: Path) -> None:
    models = load_models(default_model_path())
    path = tmp_path / "model.npz"
    _parallel(3, lambda _: [save_models(models, path) for _ in range(3)])
    back = load_models(path)
    np.testing.assert_array_equal(back.type_free.coef, models.type_free.coef)
    _no_temporaries(tmp_path)


def _dataset(n: int) -> GraspDataset:
    rng = np.random.default_rng(n)
    return GraspDataset(
        theta=rng.normal(size=(n, 14)),
        planned_type=np.zeros(n, dtype=np.int64),
        executed_type=np.zeros(n, dtype=np.int64),
        label=np.ones(n, dtype=np.bool_),
        features=rng.normal(size=(n, 15)),
        protocol_hash="abc",
    )


def test_dataset_shards_saved_in_parallel_and_temporaries_skipped(tmp_path: Path) -> None:
    path = tmp_path / "shard-000000.npz"
    _parallel(4, lambda i: [_dataset(5 + i).save(path) for _ in range(5)])
    assert len(GraspDataset.load(path).theta) in {5, 6, 7, 8}
    # a writer's temporary beside the shards (a crash mid-write) is not read as a shard
    (tmp_path / ".shard-000001.npz.k3j9x0.tmp").write_bytes(b"partial")
    (tmp_path / "shard-000002.tmp.npz").write_bytes(b"partial")  # the first version's name
    assert len(load_dataset(tmp_path).theta) == len(GraspDataset.load(path).theta)
    assert _next_shard(tmp_path) == 1


def test_download_manifest_saved_in_parallel(tmp_path: Path) -> None:
    (tmp_path / ".downloads").mkdir()
    entries = [{f"obj{i}/google_16k": {"sha256": str(i) * 64}} for i in range(4)]
    _parallel(4, lambda i: [_save_manifest(tmp_path, entries[i]) for _ in range(20)])
    assert _manifest(tmp_path) in entries
    _no_temporaries(tmp_path)
