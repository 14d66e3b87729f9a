"""Concurrent writers into one directory: unique temporary files, so none crashes or leaves a
half-written or temporary file behind (two ``report`` commands, a ``bench`` beside a ``report``)."""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

from bench_helpers import write_golden_results

from grasp_type_bench._atomic import is_temp_file
from grasp_type_bench.bench.report import REPORT_FILES, _write, write_report
from grasp_type_bench.bench.store import read_results


def _run_threads(n: int, work: Callable[[int], None]) -> list[BaseException]:
    barrier = threading.Barrier(n)
    errors: list[BaseException] = []

    def run(i: int) -> None:
        barrier.wait()
        try:
            work(i)
        except BaseException as exc:  # collected: the assertion below names them
            errors.append(exc)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return errors


def test_concurrent_reports_into_one_directory_never_crash(tmp_path: Path) -> None:
    results = tmp_path / "results"
    write_golden_results(results)
    expected = write_report(results, tmp_path / "alone", plots=False)

    def report(_: int) -> None:
        for _ in range(2):
            write_report(results, results, plots=False)  # into the results directory itself

    errors = _run_threads(3, report)
    assert not errors, [repr(e) for e in errors]
    assert not [p for p in results.iterdir() if is_temp_file(p)]
    for name in REPORT_FILES.values():
        assert (results / name).read_bytes() == (expected.out_dir / name).read_bytes()
    assert read_results(results).records  # the results file is untouched by the reports


def test_report_file_writer_hammered_from_threads(tmp_path: Path) -> None:
    # the first version wrote every report file through one fixed ".report.md.tmp": two writers
    # renamed each other's file away (FileNotFoundError)
    path = tmp_path / "report.md"
    texts = [f"# report {i}\n" * 200 for i in range(6)]
    errors = _run_threads(6, lambda i: [_write(path, texts[i]) for _ in range(40)])
    assert not errors, [repr(e) for e in errors]
    assert path.read_text() in texts
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]
